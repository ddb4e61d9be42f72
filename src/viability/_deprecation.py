"""Old import paths of names that moved, kept for one release (internal).

A package or module whose public names moved gives itself a module ``__getattr__`` from
:func:`moved_names`: the old path still returns the very same object, with a
:class:`DeprecationWarning` naming its new home. Nothing here is imported eagerly, so an old
path costs nothing until it is used.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping
from typing import Any


def moved_names(module: str, homes: Mapping[str, str],
                lazy: Mapping[str, str] | None = None) -> Callable[[str], Any]:
    """A module ``__getattr__`` for names that moved (with a warning) or load lazily (without).

    Args:
        module: The module's name (its ``__name__``), for the messages.
        homes: Old name -> the module that is its home now.
        lazy: Name -> the module it is loaded from on first use, silently (a name of the
            module's own API whose import is deferred, e.g. to keep an extra optional).

    Returns:
        The ``__getattr__`` to assign in ``module``.
    """
    deferred = dict(lazy or {})

    def __getattr__(name: str) -> Any:
        if name in deferred:
            return getattr(importlib.import_module(deferred[name]), name)
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        warnings.warn(f"{module}.{name} has moved to {home}.{name}; the old path is "
                      f"deprecated and goes in the next release", DeprecationWarning,
                      stacklevel=2)
        return getattr(importlib.import_module(home), name)

    return __getattr__
