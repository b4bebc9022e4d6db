"""``DiffusionDrivePolicy``: the LeRobot face of the DiffusionDrive-style baseline.

Batches, BEV history and the online interface: :mod:`meanfuser_policy.policy.modeling_bev_planner`.
The anchors are fitted on the training dataset's plans when ``lerobot-train`` builds the policy
(buffers: saved and restored with the weights).
"""

from __future__ import annotations

from meanfuser_policy.model.diffusiondrive import DiffusionDriveModel
from meanfuser_policy.policy.configuration_diffusiondrive import DiffusionDriveConfig
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy


class DiffusionDrivePolicy(BevPlannerPolicy):
    config_class = DiffusionDriveConfig
    name = "diffusiondrive"
    writes_proposals = True

    def build_model(self) -> DiffusionDriveModel:
        return DiffusionDriveModel(self.config, self.encoder_image_shape(), self.state_dim())
