"""Policy registry: names -> TensorDict modules ready for a TorchRL collector.

Two kinds of entries:

- factories ``(**kwargs) -> TensorDictModule``: built in ``constant_velocity``, ``reference`` (the
  privileged PDM-Closed-like planner), ``demonstrator``; other packages add theirs through the
  entry-point group ``meanfuser_policy.policies`` or at run time with :func:`register_policy`;
- named checkpoints (:func:`register_checkpoint`): a name for a location, which is a local
  ``save_pretrained`` directory, a LeRobot training output (``.../checkpoints/last/pretrained_model`` is
  found from the run directory or the checkpoint directory), or a Hugging Face repo id resolved from the
  local cache (``HF_HUB_OFFLINE=1``: nothing is downloaded). Built in: ``meanfuser``, the small default
  checkpoint shipped in the package (:data:`DEFAULT_CHECKPOINT`).

:func:`make_policy` takes a registered name or directly a location; the checkpoint's ``config.json``
``type`` picks the TensorDict face: this package's planners (``meanfuser`` and its baselines) ->
:class:`~meanfuser_policy.policy.tensordict_module.PlannerActor`; any other LeRobot policy type (e.g.
LeRobot's ``diffusion`` trained on our data) -> :class:`~meanfuser_policy.policy.lerobot_actor.LeRobotActor`.
"""

from __future__ import annotations

import importlib.metadata
import hashlib
import json
import logging
from collections.abc import Callable
from pathlib import Path

from tensordict.nn import TensorDictModuleBase

logger = logging.getLogger(__name__)

ENTRY_POINT_GROUP = "meanfuser_policy.policies"
_FACTORIES: dict[str, Callable[..., TensorDictModuleBase]] = {}
_CHECKPOINTS: dict[str, str] = {}
DEFAULT_CHECKPOINT = Path(__file__).parent / "checkpoints" / "meanfuser_default"
"""The small MeanFuser checkpoint trained by ``recipes/train_meanfuser.sh`` and shipped in the package."""
_entry_points_loaded = False


def register_policy(name: str, factory: Callable[..., TensorDictModuleBase], overwrite: bool = False) -> None:
    """Register ``factory`` under ``name``; an existing name needs ``overwrite=True``."""
    if name in _FACTORIES and not overwrite:
        raise ValueError(f"policy registry: {name!r} is already registered; pass overwrite=True to replace it")
    _FACTORIES[name] = factory


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in _FACTORIES:
            continue
        try:
            _FACTORIES[ep.name] = ep.load()
        except Exception:  # a broken third-party entry must not hide the others
            logger.exception("policy registry: could not load entry point %s = %s", ep.name, ep.value)


def register_checkpoint(name: str, location: str | Path, overwrite: bool = False) -> None:
    """Register a checkpoint ``location`` (see the module docstring) under ``name``."""
    if (name in _CHECKPOINTS or name in _FACTORIES) and not overwrite:
        raise ValueError(f"policy registry: {name!r} is already registered; pass overwrite=True to replace it")
    _CHECKPOINTS[name] = str(location)


def list_policies() -> list[str]:
    """Every registered name: factories and named checkpoints."""
    _load_entry_points()
    return sorted({*_FACTORIES, *_CHECKPOINTS})


def resolve_checkpoint(location: str | Path) -> Path:
    """The ``save_pretrained`` directory of a checkpoint location (see the module docstring)."""
    path = Path(location)
    if path.exists():
        for candidate in (path, path / "pretrained_model", path / "checkpoints" / "last" / "pretrained_model"):
            if (candidate / "config.json").is_file() and (candidate / "model.safetensors").is_file():
                return candidate
        raise FileNotFoundError(f"checkpoint {location}: no config.json + model.safetensors here, in pretrained_model/ or in checkpoints/last/pretrained_model/")
    if str(location).count("/") == 1 and not str(location).startswith((".", "/")):
        from huggingface_hub import snapshot_download
        from huggingface_hub.errors import LocalEntryNotFoundError

        try:
            return Path(snapshot_download(str(location), local_files_only=True))
        except LocalEntryNotFoundError as e:
            raise FileNotFoundError(f"checkpoint {location}: not a local path, and the Hugging Face repo is not in the local cache (offline: nothing is downloaded)") from e
    raise FileNotFoundError(f"checkpoint {location}: no such directory")


def load_checkpoint(location: str | Path, **kwargs) -> TensorDictModuleBase:
    """The TensorDict module of a checkpoint, chosen by the ``type`` in its ``config.json``."""
    path = resolve_checkpoint(location)
    policy_type = json.loads((path / "config.json").read_text()).get("type")
    from lerobot.configs import PreTrainedConfig

    import lerobot.policies  # noqa: F401  (registers LeRobot's own policy types, e.g. diffusion)
    import lerobot_policy_meanfuser  # noqa: F401  (registers this package's policy types)
    from meanfuser_policy.policy.configuration_bev_planner import BevPlannerConfig

    known = PreTrainedConfig.get_known_choices()
    if policy_type not in known:
        raise ValueError(f"checkpoint {location}: policy type {policy_type!r} is not a registered LeRobot policy type ({sorted(known)})")
    if issubclass(known[policy_type], BevPlannerConfig):
        from meanfuser_policy.policy.tensordict_module import PlannerActor

        return PlannerActor.from_pretrained(path, **kwargs)
    from meanfuser_policy.policy.lerobot_actor import LeRobotActor

    return LeRobotActor.from_pretrained(path, **kwargs)


def policy_fingerprint(name: str) -> dict:
    """What identifies a policy's results: its name and, for a checkpoint, the SHA-256 of its weights
    (two paths to the same weights match; a retrained checkpoint at the same path does not)."""
    _load_entry_points()
    if name in _FACTORIES:
        return {"policy": name}
    location = _CHECKPOINTS.get(name, name)
    try:
        weights = resolve_checkpoint(location) / "model.safetensors"
    except FileNotFoundError:
        return {"policy": name}
    return {"policy": name, "weights_sha256": hashlib.sha256(weights.read_bytes()).hexdigest()}


def make_policy(name: str, **kwargs) -> TensorDictModuleBase:
    """A TensorDict module for a registered ``name`` or a checkpoint location."""
    _load_entry_points()
    if name in _FACTORIES:
        return _FACTORIES[name](**kwargs)
    if name in _CHECKPOINTS:
        return load_checkpoint(_CHECKPOINTS[name], **kwargs)
    if Path(name).exists() or name.count("/") == 1:
        return load_checkpoint(name, **kwargs)
    raise KeyError(f"policy registry: unknown policy {name!r}; registered: {list_policies()} (or pass a checkpoint path)")


def _register_builtins() -> None:
    from meanfuser_policy.eval import policies

    register_policy("constant_velocity", policies.constant_velocity_policy)
    register_policy("reference", policies.reference_policy)
    register_policy("demonstrator", policies.demonstrator_policy)
    register_checkpoint("meanfuser", DEFAULT_CHECKPOINT)


_register_builtins()
