"""The page itself: the header, one section per part, the targets, the losses, the run time."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ._format import _table
from .batch import _batch
from .header import _header
from .jerk import _jerk
from .losses import _losses
from .mpc import _mpc
from .onestep import _onestep
from .polygon import _polygon
from .quality import _quality
from .realtime import _realtime
from .scaling import _scaling

__all__ = ["render_markdown"]

_Part = Callable[[dict[str, Any]], list[str]]

_PARTS: dict[str, tuple[str, _Part]] = {
    "polygon": ("Optimal polygon", _polygon), "mpc": ("MPC", _mpc),
    "scaling": ("Scaling", _scaling), "quality": ("Tracking quality", _quality),
    "onestep": ("One-step robot bounds", _onestep), "batch": ("Batch safety filter", _batch),
    "realtime": ("Real-time: the compiled MPC step", _realtime),
    "jerk": ("Jerk-limited joints", _jerk)}


def render_markdown(result: dict[str, Any]) -> str:
    """The performance page of a ``viability bench`` result (module docstring).

    Args:
        result: A :func:`~viability.lab.bench.run_benchmarks` result, or a results file read back
            (:func:`~viability.lab.bench.results.read_results`).

    Returns:
        The page, Markdown, ending with one newline; the same result gives the same text.

    Raises:
        KeyError: ``result`` lacks the ``machine`` block or a key that a part it holds needs.

    Examples:
        >>> page = render_markdown({"machine": {"cpu": "X", "cores": 2}, "seconds": {}})
        >>> page.splitlines()[0], "| logical cores | 2 |" in page
        ('# Performance', True)
    """
    lines = _header(result)
    for part, (title, render) in _PARTS.items():
        d = result.get(part)
        if not isinstance(d, dict):
            continue
        if "error" in d:
            lines += [f"## {title}", "", f"Not measured in this run: {d['error']}", ""]
        else:
            lines += render(d)
    targets = result.get("targets") or []
    if targets:
        lines += ["## Targets", "", *_table(
            ["target", "measured", "met"],
            [[t["target"], t["measured"], "met" if t["met"] else "**missed**"]
             for t in targets]), ""]
    losses = _losses(result)
    if losses:
        lines += ["## Where we lose", "",
                  "Computed from the numbers above; each line appears only when they say so.",
                  "", *(f"- {s}" for s in losses), ""]
    secs = result.get("seconds") or {}
    if secs:
        lines += ["## Run time", "", *_table(
            ["part", "wall time"], [[k, f"{v:,.0f} s" if v >= 10 else f"{v:.1f} s"]
                                    for k, v in secs.items()], right=(1,)), ""]
    bad = result.get("non_finite")
    if bad:
        lines += ["Numbers that were not finite (null in the results file): "
                  + "; ".join(f"`{b}`" for b in bad) + ".", ""]
    return "\n".join(lines).rstrip("\n") + "\n"
