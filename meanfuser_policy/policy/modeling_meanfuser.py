"""``MeanFuserPolicy``: the LeRobot policy, a thin shell over :class:`~meanfuser_policy.model.meanfuser.MeanFuserModel`.

Batches, BEV history and the online interface: :mod:`meanfuser_policy.policy.modeling_bev_planner`.

The codec statistics and the GMN are fitted on the training dataset's plans when the policy is built
for training (``lerobot-train`` passes ``dataset_meta``): the ``action`` column is read from the
dataset's parquet files. They are buffers, so ``save_pretrained`` stores them and ``from_pretrained``
(and ``lerobot-train --resume``) restore them exactly.
"""

from __future__ import annotations

from meanfuser_policy.model.meanfuser import MeanFuserModel
from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy


class MeanFuserPolicy(BevPlannerPolicy):
    config_class = MeanFuserConfig
    name = "meanfuser"
    writes_proposals = True

    def build_model(self) -> MeanFuserModel:
        return MeanFuserModel(self.config, self.encoder_image_shape(), self.state_dim())
