"""Formatting helpers of the performance page: durations, ratios, tables, dates."""

from __future__ import annotations

import datetime
from collections.abc import Sequence
from typing import Any


def _t(s: float | None) -> str:
    """A duration [s] in µs, ms or s, three to four significant digits ('–' for None)."""
    if s is None:
        return "–"
    a = abs(s)
    if a < 1e-3:
        return f"{s * 1e6:,.1f} µs"
    if a < 1.0:
        return f"{s * 1e3:,.2f} ms"
    return f"{s:,.2f} s"


def _x(r: float | None) -> str:
    """A ratio: ``6,868×``, ``13.5×``, ``1.07×`` ('–' for None)."""
    if r is None:
        return "–"
    if abs(r) >= 100:
        return f"{r:,.0f}×"
    if abs(r) >= 10:
        return f"{r:.1f}×"
    return f"{r:.2f}×"


def _q(r: float | None) -> str:
    """A tracking ratio (RMS over the ceiling's): three decimals below 10, ``1.003×``."""
    return _x(r) if r is None or abs(r) >= 10 else f"{r:.3f}×"


def _g(v: float | None, digits: int = 3) -> str:
    """A number to ``digits`` significant digits ('–' for None)."""
    return "–" if v is None else f"{v:.{digits}g}"


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.0f} %"


def _ratio(num: float | None, den: float | None) -> float | None:
    return None if num is None or den is None or den == 0 else num / den


def _yes(v: Any) -> str:
    return "yes" if v else "**no**"


def _cell(v: Any) -> str:
    return str(v).replace("|", "\\|").replace("\n", " ")


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]],
           right: Sequence[int] = ()) -> list[str]:
    """A Markdown table; columns in ``right`` are right-aligned."""
    sep = ["---:" if i in right else "---" for i in range(len(head))]
    return ["| " + " | ".join(_cell(h) for h in head) + " |", "| " + " | ".join(sep) + " |",
            *["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]]


def _load(la: Sequence[float] | None) -> str:
    return "not available" if not la else " / ".join(f"{v:.2f}" for v in la)


def _duration(start: str | None, end: str | None) -> str | None:
    """``"24 min 10 s"`` between two ISO 8601 date-times (None if either is missing)."""
    if not start or not end:
        return None
    try:
        s = (datetime.datetime.fromisoformat(end)
             - datetime.datetime.fromisoformat(start)).total_seconds()
    except ValueError:
        return None
    m, sec = divmod(round(s), 60)
    h, m = divmod(m, 60)
    return (f"{h} h {m} min {sec} s" if h else f"{m} min {sec} s" if m else f"{sec} s")


def _utc(iso: str | None) -> str:
    """``2026-12-21T19:22:39+00:00`` -> ``2026-12-21 19:22:39 UTC``."""
    if not iso:
        return "not recorded"
    try:
        d = datetime.datetime.fromisoformat(iso)
    except ValueError:
        return iso
    if d.utcoffset() == datetime.timedelta(0):
        return d.strftime("%Y-%m-%d %H:%M:%S UTC")
    return iso


def _settings(d: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                     for k, v in d.items()) or "defaults"


def _statuses(d: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in d.items())


def _mrad(v: float | None) -> str:
    """Radians in mrad, four significant digits."""
    return "–" if v is None else f"{v * 1e3:.4g}"



def _stress_side(st: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """(ours side by side, ours alone) of a stress or scaling row."""
    side = st.get("daqp_side_by_side", st["daqp"])
    alone = st.get("daqp_alone")
    return side, alone

