"""Policy registry: names -> factories of TensorDict modules ready for a TorchRL collector.

Built in: ``constant_velocity``, ``reference`` (the privileged PDM-Closed-like planner), ``demonstrator``.
Other packages add entries through the entry-point group ``meanfuser_policy.policies`` (each entry
point loads to a factory ``(**kwargs) -> TensorDictModule``), or at run time with :func:`register_policy`.
"""

from __future__ import annotations

import importlib.metadata
import logging
from collections.abc import Callable

from tensordict.nn import TensorDictModuleBase

logger = logging.getLogger(__name__)

ENTRY_POINT_GROUP = "meanfuser_policy.policies"
_FACTORIES: dict[str, Callable[..., TensorDictModuleBase]] = {}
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


def list_policies() -> list[str]:
    """Every registered policy name."""
    _load_entry_points()
    return sorted(_FACTORIES)


def make_policy(name: str, **kwargs) -> TensorDictModuleBase:
    """A fresh TensorDict module for ``name``."""
    _load_entry_points()
    if name not in _FACTORIES:
        raise KeyError(f"policy registry: unknown policy {name!r}; registered: {sorted(_FACTORIES)}")
    return _FACTORIES[name](**kwargs)


def _register_builtins() -> None:
    from meanfuser_policy.eval import policies

    register_policy("constant_velocity", policies.constant_velocity_policy)
    register_policy("reference", policies.reference_policy)
    register_policy("demonstrator", policies.demonstrator_policy)


_register_builtins()
