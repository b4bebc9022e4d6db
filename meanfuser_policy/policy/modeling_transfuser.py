"""``TransFuserPolicy``: the LeRobot face of the TransFuser-style regression baseline.

Batches, BEV history and the online interface: :mod:`meanfuser_policy.policy.modeling_bev_planner`.
With ``normalize_targets`` the plan statistics are fitted on the training dataset's plans when
``lerobot-train`` builds the policy (buffers: saved and restored with the weights).
"""

from __future__ import annotations

from meanfuser_policy.model.transfuser import TransFuserModel
from meanfuser_policy.policy.configuration_transfuser import TransFuserConfig
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy


class TransFuserPolicy(BevPlannerPolicy):
    config_class = TransFuserConfig
    name = "transfuser"

    def build_model(self) -> TransFuserModel:
        return TransFuserModel(self.config, self.encoder_image_shape(), self.state_dim())
