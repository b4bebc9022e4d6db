"""The benchmark's cells: one trained (or re-evaluated) method each, on one shared budget.

Fairness (issue 5): every learned method trains on the same dataset with the same budget (steps, batch,
learning-rate schedule), the same scene encoder (widths, BEV history) and the same training seed unless
the cell is a seed repeat; checkpoints are chosen on the validation seeds and evaluated on the same
test seeds. A cell differs from MeanFuser only in the fields it names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig

BUDGET = {"steps": 5000, "batch_size": 32}
"""The 2-core CPU budget (recipes/train_meanfuser.sh): about 30-60 minutes per training run."""
SHARED_POLICY = {
    "encoder_ffn_dim": 256,
    "optimizer_lr": 5e-4,
    "bev_history_frames": 2,
}
"""Fields every learned method of this package trains with (the encoder and the optimiser)."""
MEANFUSER_CPU = {"head_ffn_dim": 512, "arm_ffn_dim": 256, "arm_hidden_dim": 256}
"""MeanFuser's CPU widths (recipes/train_meanfuser.sh)."""
SEED = 1000
FLOW_MATCHING = {"prob_r_eq_t": 1.0, "sampler_mean_velocity": False}
"""Flow matching as a MeanFuser switch: the loss always at r = t, the sampler's Euler steps use v(z, t)."""


@dataclass(frozen=True)
class Cell:
    """One row of the benchmark.

    Args:
        name: the row's name and its directory under ``outputs/benchmark`` / ``reports/benchmark/eval``.
        label: the row's name in the report's tables and figures.
        policy_type: the LeRobot policy type trained.
        policy: ``--policy.<field>=<value>`` for ``lerobot-train`` (on top of :data:`SHARED_POLICY`).
        seed: the training seed.
        trained_by: an evaluation-only cell: the cell whose checkpoint it evaluates.
        eval_overrides: config fields changed at evaluation (e.g. ``num_inference_steps``).
        groups: the report tables the row appears in.
        shared: the cell is one of this package's planners and trains with :data:`SHARED_POLICY`; an
            external peer (LeRobot's diffusion policy) keeps its own defaults except ``policy``.
        num_proposals: plans per scene for a method without MeanFuser's ``num_proposals`` field
            (None: that field, as trained).
    """

    name: str
    label: str
    policy_type: str = "meanfuser"
    policy: dict = field(default_factory=dict)
    seed: int = SEED
    trained_by: str | None = None
    eval_overrides: dict = field(default_factory=dict)
    groups: tuple[str, ...] = ()
    shared: bool = True
    num_proposals: int | None = None

    @property
    def proposals(self) -> int:
        """How many plans the method proposes per scene (the coverage tables' "proposals" column)."""
        if self.num_proposals is not None:
            return self.num_proposals
        return self.policy.get("num_proposals", MeanFuserConfig.num_proposals)

    @property
    def run_name(self) -> str:
        """The training run this cell's checkpoint comes from."""
        return self.trained_by or self.name


def _meanfuser(name: str, label: str, groups: tuple[str, ...], seed: int = SEED, **fields) -> Cell:
    return Cell(name, label, "meanfuser", {**MEANFUSER_CPU, **fields}, seed=seed, groups=groups)


CELLS: tuple[Cell, ...] = (
    _meanfuser("meanfuser", "MeanFuser (GMN + MeanFlow N=1 + ARM) = M2", ("main", "modules", "components", "multimodality", "seeds")),
    Cell("transfuser", "TransFuser-style (MLP regression)", "transfuser", {"head_ffn_dim": 512}, groups=("main", "modules"),
         num_proposals=1),
    Cell("diffusiondrive", "DiffusionDrive-style (20 anchors, 2 DDIM steps)", "diffusiondrive", {"decoder_ffn_dim": 256},
         groups=("main", "modules"), num_proposals=20),
    _meanfuser("flow_matching_n1", "flow matching (r = t), Euler N=1", ("main", "steps", "seeds"), **FLOW_MATCHING),
    *(Cell(f"flow_matching_n{n}", f"flow matching, N={n}" + (" (GoalFlow-like)" if n == 10 else ""), trained_by="flow_matching_n1",
           eval_overrides={"num_inference_steps": n}, groups=("main", "steps"))
      for n in (2, 5, 10)),
    _meanfuser("m0_gaussian_classifier", "M0: Gaussian + classifier", ("modules", "multimodality"), prior="gaussian",
               selector="classifier"),
    _meanfuser("m1_gmn_classifier", "M1: GMN + classifier", ("modules", "multimodality"), selector="classifier"),
    _meanfuser("m3_gmn_average", "M3: GMN + proposal average", ("modules",), selector="average"),
    _meanfuser("meanfuser_seed2", "MeanFuser, training seed 2", ("seeds",), seed=SEED + 1),
    # The strongest learned baseline gets the second training seed: flow matching, whose N = 1 row led the
    # baselines on both scenarios' mean episode PDMS when this cell was added (N = 1: 0.854 / 0.974,
    # TransFuser-style 0.631 / 0.981, DiffusionDrive-style 0.737 / 0.823).
    _meanfuser("flow_matching_n1_seed2", "flow matching N=1, training seed 2", ("seeds",), seed=SEED + 1, **FLOW_MATCHING),
    *(_meanfuser(f"gmn_k{k}", f"GMN K={k}", ("components",), num_proposals=k) for k in (2, 16, 32)),
    _meanfuser("gmn_manual", "GMN K=8, manual centres", ("components",), gmn_method="manual"),
    # Not in the paper: MeanFuser's ARM plans from the context and ignores its proposals
    # (reports/benchmark/discussion.md); this row anchors the ARM's plan on its score-weighted proposals.
    _meanfuser("meanfuser_residual_arm", "M2 with a residual ARM (not in the paper)", ("modules",), selector="residual_arm"),
    # LeRobot's own diffusion policy, adapted only where this data and machine require it: each action is
    # already a 4 s plan, so it predicts 8 of them (4 s, the shortest horizon its U-Net allows) and
    # executes one per step like every planner here; the last 6 frames of an episode lack that future
    # (LeRobot's rule: horizon - n_action_steps - n_obs_steps + 1); no ImageNet weights can be downloaded.
    Cell("lerobot_diffusion", "LeRobot diffusion policy (external)", "diffusion",
         {"horizon": 8, "n_action_steps": 1, "drop_n_last_frames": 6, "pretrained_backbone_weights": None,
          "down_dims": (128, 256, 512)},
         groups=("main",), shared=False, num_proposals=1),
)


def cell(name: str) -> Cell:
    for c in CELLS:
        if c.name == name:
            return c
    raise KeyError(f"benchmark cell {name!r}: unknown; cells: {[c.name for c in CELLS]}")
