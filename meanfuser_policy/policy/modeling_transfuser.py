"""``TransFuserPolicy``: the LeRobot face of the TransFuser-style regression baseline.

Batches, BEV history and the online interface: :mod:`meanfuser_policy.policy.modeling_bev_planner`.
With ``normalize_targets`` the plan statistics are fitted on the training dataset's plans when
``lerobot-train`` builds the policy (buffers: saved and restored with the weights).
"""

from __future__ import annotations

import logging

from meanfuser_policy.model.transfuser import TransFuserModel
from meanfuser_policy.policy.configuration_transfuser import TransFuserConfig
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy, dataset_plans

logger = logging.getLogger(__name__)


class TransFuserPolicy(BevPlannerPolicy):
    config_class = TransFuserConfig
    name = "transfuser"

    def __init__(self, config: TransFuserConfig, dataset_stats=None, dataset_meta=None, **kwargs) -> None:
        super().__init__(config)
        self.model = TransFuserModel(config, self.encoder_image_shape(), self.state_dim())
        if dataset_meta is not None and getattr(dataset_meta, "root", None) is not None and config.normalize_targets:
            plans = dataset_plans(dataset_meta.root)
            self.model.fit_plan_statistics(plans)
            logger.info("TransFuser: fitted the plan statistics on %d plans of %s", len(plans), dataset_meta.root)
