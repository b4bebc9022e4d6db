"""``MeanFuserPolicy``: the LeRobot policy, a thin shell over :class:`~meanfuser_policy.model.meanfuser.MeanFuserModel`.

Batches, BEV history and the online interface: :mod:`meanfuser_policy.policy.modeling_bev_planner`.

The codec statistics and the GMN are fitted on the training dataset's plans when the policy is built
for training (``lerobot-train`` passes ``dataset_meta``): the ``action`` column is read from the
dataset's parquet files. They are buffers, so ``save_pretrained`` stores them and ``from_pretrained``
(and ``lerobot-train --resume``) restore them exactly.
"""

from __future__ import annotations

import logging

from meanfuser_policy.model.meanfuser import MeanFuserModel
from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy, dataset_plans

logger = logging.getLogger(__name__)


class MeanFuserPolicy(BevPlannerPolicy):
    config_class = MeanFuserConfig
    name = "meanfuser"
    writes_proposals = True

    def __init__(self, config: MeanFuserConfig, dataset_stats=None, dataset_meta=None, **kwargs) -> None:
        super().__init__(config)
        self.model = MeanFuserModel(config, self.encoder_image_shape(), self.state_dim())
        if dataset_meta is not None and getattr(dataset_meta, "root", None) is not None:
            plans = dataset_plans(dataset_meta.root)
            self.model.fit_prior(plans)
            logger.info("MeanFuser: fitted the codec and the %s prior on %d plans of %s", config.prior, len(plans), dataset_meta.root)
