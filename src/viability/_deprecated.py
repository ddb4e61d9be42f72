"""Forwarding of deprecated module paths: a module-level ``__getattr__`` that warns.

A deprecated module (its docstring starts with "Deprecated alias") keeps its old names for one
release by forwarding each to its new home, with a :class:`DeprecationWarning` naming the new
path; the new module is imported only when an old name is used, so the alias imports nothing
upwards at import time. The module defines ``__getattr__`` as a one-line call of the function
:func:`forwarder` returns (so that the warning points at the caller). It defines no
``__dir__``: tools that walk ``dir(module)`` (pytest's collection, for one) would trip every
warning; the old names stay in the module's ``__all__``, so ``from ... import *`` still works.

Examples:
    >>> import warnings
    >>> get = forwarder("old.place", {"REL_TOL": "viability.certify.tolerance"})
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     value = get("REL_TOL")
    >>> value, str(caught[0].message)
    (1e-09, 'old.place.REL_TOL is deprecated; use viability.certify.tolerance.REL_TOL')
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["forwarder"]


def forwarder(old: str, new: Mapping[str, str | tuple[str, str]]) -> Callable[[str], Any]:
    """The ``__getattr__`` of module ``old``, whose names moved.

    Args:
        old: The deprecated module's name.
        new: Per old name, the new module (same name there) or ``(module, new name)``.
    """
    table = {k: (v, k) if isinstance(v, str) else v for k, v in new.items()}

    def __getattr__(name: str) -> Any:
        if name not in table:
            raise AttributeError(f"module {old!r} has no attribute {name!r}")
        module, attr = table[name]
        # stacklevel 3: past this function and the module's own __getattr__, at the caller
        warnings.warn(f"{old}.{name} is deprecated; use {module}.{attr}", DeprecationWarning,
                      stacklevel=3)
        return getattr(importlib.import_module(module), attr)

    return __getattr__
