"""Old import paths of names that moved, kept for one release (internal).

A package or module whose public names moved gives itself a module ``__getattr__`` from
:func:`moved_names` (``__getattr__ = moved_names(__name__, {...})``, so that the warning points
at the caller); a deprecated module (its docstring starts with "Deprecated alias") defines no
``__dir__``, because tools that walk ``dir(module)`` (pytest's collection) would trip every
warning. For the names moved: the old path still returns the very same object, with a
:class:`DeprecationWarning` naming its new home. Nothing here is imported eagerly, so an old
path costs nothing until it is used.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping
from typing import Any


def moved_names(module: str, homes: Mapping[str, str | tuple[str, str]],
                lazy: Mapping[str, str] | None = None) -> Callable[[str], Any]:
    """A module ``__getattr__`` for names that moved (with a warning) or load lazily (without).

    Args:
        module: The module's name (its ``__name__``), for the messages.
        homes: Old name -> the module that is its home now (same name there), or
            ``(module, new name)`` for a name that was renamed too.
        lazy: Name -> the module it is loaded from on first use, silently (a name of the
            module's own API whose import is deferred, e.g. to keep an extra optional).

    Returns:
        The ``__getattr__`` to assign in ``module``.
    """
    deferred = dict(lazy or {})
    table = {k: (v, k) if isinstance(v, str) else v for k, v in homes.items()}

    def __getattr__(name: str) -> Any:
        if name in deferred:
            return getattr(importlib.import_module(deferred[name]), name)
        if name not in table:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        home, new = table[name]
        warnings.warn(f"{module}.{name} is deprecated; use {home}.{new} (the old path goes in "
                      f"the next release)", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(home), new)

    return __getattr__
