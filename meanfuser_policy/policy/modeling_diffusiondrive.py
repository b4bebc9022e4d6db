"""``DiffusionDrivePolicy``: the LeRobot face of the DiffusionDrive-style baseline.

Batches, BEV history and the online interface: :mod:`meanfuser_policy.policy.modeling_bev_planner`.
The anchors are fitted on the training dataset's plans when ``lerobot-train`` builds the policy
(buffers: saved and restored with the weights).
"""

from __future__ import annotations

import logging

from meanfuser_policy.model.diffusiondrive import DiffusionDriveModel
from meanfuser_policy.policy.configuration_diffusiondrive import DiffusionDriveConfig
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy, dataset_plans

logger = logging.getLogger(__name__)


class DiffusionDrivePolicy(BevPlannerPolicy):
    config_class = DiffusionDriveConfig
    name = "diffusiondrive"
    writes_proposals = True

    def __init__(self, config: DiffusionDriveConfig, dataset_stats=None, dataset_meta=None, **kwargs) -> None:
        super().__init__(config)
        self.model = DiffusionDriveModel(config, self.encoder_image_shape(), self.state_dim())
        if dataset_meta is not None and getattr(dataset_meta, "root", None) is not None:
            plans = dataset_plans(dataset_meta.root)
            self.model.fit_anchors(plans)
            logger.info("DiffusionDrive: fitted %d anchors on %d plans of %s", config.num_anchors, len(plans), dataset_meta.root)
