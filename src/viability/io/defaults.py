"""Per-joint defaults (``PATTERN=VALUE``) and joint-name patterns, for :mod:`viability.io.describe`.

The first pattern (an exact name or an :mod:`fnmatch` glob) that matches a joint gives its
value, so put specific patterns first (``panda_finger*=1 *=10``); a bare number means
``*=VALUE``.
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from viability.errors import DescriptionError

__all__ = ["Defaults", "match_names", "parse_defaults"]

#: Per-joint defaults: a number for every joint, ``{pattern: value}`` or ``(pattern, value)``
#: pairs, or strings ``"PATTERN=VALUE"`` / ``"VALUE"``; None for no default.
Defaults = float | Mapping[str, float] | Sequence[tuple[str, float] | str] | None


def _number(what: str, raw: Any) -> float:
    try:
        val = float(raw)
    except (TypeError, ValueError):
        val = math.nan
    if isinstance(raw, bool) or not math.isfinite(val) or val <= 0:
        raise DescriptionError(f"{what} must be a finite number > 0, got {raw!r}")
    return val


def _pair(what: str, item: tuple[str, float] | str) -> tuple[str, float]:
    if isinstance(item, str):
        pattern, sep, raw = item.rpartition("=")
        label = f"{what} for {pattern.strip()!r}" if sep else what
        return (pattern.strip() if sep else "*"), _number(label, raw.strip())
    name, val = item
    return str(name), _number(f"{what} for {name!r}", val)


def parse_defaults(what: str, value: Defaults) -> tuple[tuple[str, float], ...]:
    """Normalise per-joint defaults to ``(pattern, value)`` pairs, in order.

    Args:
        what: Parameter name for error messages (``"default_acceleration"``).
        value: See :data:`Defaults`; strings may hold several comma-separated items.

    Returns:
        ``(pattern, value)`` pairs; the first that matches a joint applies.

    Examples:
        >>> parse_defaults("default_acceleration", ["panda_finger*=1", "10"])
        (('panda_finger*', 1.0), ('*', 10.0))
    """
    if value is None:
        return ()
    if isinstance(value, bool):
        raise DescriptionError(f"{what} must be a finite number > 0, got {value!r}")
    if isinstance(value, int | float):
        return (("*", _number(what, value)),)
    if isinstance(value, str):
        value = [value]
    if isinstance(value, Mapping):
        items: Iterable[tuple[str, float] | str] = list(value.items())
    else:
        items = [p for v in value for p in (v.split(",") if isinstance(v, str) else [v])]
    return tuple(_pair(what, item) for item in items if item != "")


def lookup_default(pairs: Sequence[tuple[str, float]], name: str) -> tuple[float, str] | None:
    """``(value, origin)`` of the first pattern matching ``name``, or None."""
    for pattern, val in pairs:
        if fnmatch.fnmatchcase(name, pattern):
            return val, "default" if pattern == "*" else f"default {pattern}"
    return None


def match_names(patterns: Sequence[str], names: Sequence[str], what: str,
                source: str) -> list[str]:
    """The names matched by exact names or :mod:`fnmatch` globs, in the order of ``names``.

    Raises:
        DescriptionError: A pattern matches no name (the message lists every name).
    """
    missing = [p for p in patterns if not any(fnmatch.fnmatchcase(n, p) for n in names)]
    if missing:
        raise DescriptionError(f"{source}: {what} {', '.join(map(repr, missing))} match no "
                               f"joint; the joints are {', '.join(names) or '(none)'}")
    return [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in patterns)]
