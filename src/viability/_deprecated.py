"""Deprecated aliases: the old import paths of the lab, kept for one release.

A shim module's docstring starts with "Deprecated alias"; its module-level ``__getattr__``
(:func:`forwarder`) warns (:class:`DeprecationWarning`, naming the new path) and forwards each
name to its new module, so importing the old path imports nothing of the new one. Old
submodules that no longer exist as files are registered as alias modules of the same kind
(:func:`alias_modules`), so ``import viability.sim.experiments`` and ``from viability.bench
import runner`` keep working.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import types
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

__all__ = ["alias_modules", "forwarder", "submodules"]


def forwarder(old: str, new: str, moved: Mapping[str, str] | None = None
              ) -> Callable[[str], Any]:
    """The ``__getattr__`` of the shim ``old``: ``old.name`` warns and returns ``new.name``.

    Args:
        old: The deprecated module's name.
        new: The module its names moved to.
        moved: Names that moved elsewhere -> their module.

    Returns:
        A module ``__getattr__``; a name none of the modules has (a dunder among them) is an
        :class:`AttributeError`, without a warning.
    """
    def __getattr__(name: str) -> Any:
        if not (name.startswith("__") and name.endswith("__")):
            target = (moved or {}).get(name, new)
            value = _lookup(target, name)
            if value is not _MISSING:
                warnings.warn(f"{old}.{name} is deprecated: use {target}.{name} ({old} is an "
                              "alias kept for one release)", DeprecationWarning, stacklevel=2)
                return value
        raise AttributeError(f"module {old!r} has no attribute {name!r}")

    return __getattr__


_MISSING = object()


def _lookup(module: str, name: str) -> Any:
    """``module.name``, or the submodule ``module.name``, or :data:`_MISSING`."""
    mod = importlib.import_module(module)
    if hasattr(mod, name):
        return getattr(mod, name)
    if hasattr(mod, "__path__") and name in submodules(module):
        return importlib.import_module(f"{module}.{name}")
    return _MISSING


def alias_modules(package: str, modules: Mapping[str, str]) -> dict[str, types.ModuleType]:
    """Register ``package.name`` as a deprecated alias of ``modules[name]``, for every name.

    Args:
        package: The deprecated package (already imported: its shim calls this).
        modules: Old submodule name -> the module it moved to.

    Returns:
        Name -> alias module, for the package to bind as attributes.
    """
    out: dict[str, types.ModuleType] = {}
    for name, new in modules.items():
        old = f"{package}.{name}"
        mod = types.ModuleType(old, f"Deprecated alias of :mod:`{new}`, kept for one release.")
        mod.__getattr__ = forwarder(old, new)  # type: ignore[method-assign]
        out[name] = sys.modules.setdefault(old, mod)
    return out


def submodules(package: str) -> list[str]:
    """The modules of the ``viability`` package ``package``, found without importing them."""
    path = Path(__file__).parent.joinpath(*package.split(".")[1:])
    return sorted(m.name for m in pkgutil.iter_modules([str(path)]))
