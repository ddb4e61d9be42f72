"""Results files: a :func:`~viability.lab.bench.run_benchmarks` result written as strict JSON.

``viability bench --out FILE.json`` writes one (:func:`write_results`) and ``viability bench
--markdown FILE.json`` reads it back (:func:`read_results`) to render the performance page
(:mod:`viability.lab.bench.markdown`). Strict JSON has no ``NaN`` or ``Infinity``: a non-finite
number of the result (a baseline that failed on a step, say) is written as ``null`` and its
path listed under ``non_finite``, so that a long run is never lost for one number.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

__all__ = ["ResultsError", "json_ready", "read_results", "write_results"]


class ResultsError(ValueError):
    """A file that is not a readable results file of ``viability bench``."""


def _finite(obj: Any, where: str, bad: list[str]) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        bad.append(f"{where} = {obj}")
        return None
    if isinstance(obj, dict):
        return {k: _finite(v, f"{where}.{k}" if where else str(k), bad) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v, f"{where}[{i}]", bad) for i, v in enumerate(obj)]
    return obj


def json_ready(result: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``result`` that strict JSON can hold.

    Args:
        result: A :func:`~viability.lab.bench.run_benchmarks` result.

    Returns:
        The same dict with every non-finite float replaced by None and, when there was one,
        ``non_finite``: the paths and values replaced (e.g. ``"mpc.cvxpy.stress.cvxpy.osqp.
        max_abs_du = inf"``).

    Examples:
        >>> json_ready({"a": [1.0, float("inf")]})
        {'a': [1.0, None], 'non_finite': ['a[1] = inf']}
    """
    bad: list[str] = []
    out: dict[str, Any] = _finite(result, "", bad)
    if bad:
        out["non_finite"] = [*out.get("non_finite", []), *bad]
    return out


def write_results(result: dict[str, Any], path: str | Path) -> dict[str, Any]:
    """Write ``result`` to ``path`` as strict JSON (indented, UTF-8, a final newline).

    Args:
        result: A :func:`~viability.lab.bench.run_benchmarks` result.
        path: The results file; its directory must exist.

    Returns:
        What was written: :func:`json_ready` of ``result``.

    Raises:
        OSError: The file cannot be written.
    """
    ready = json_ready(result)
    text = json.dumps(ready, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    Path(path).write_text(text, encoding="utf-8")
    return ready


def read_results(path: str | Path) -> dict[str, Any]:
    """Read a results file written by :func:`write_results` (or ``viability bench --json``).

    Args:
        path: The results file.

    Returns:
        The result dict.

    Raises:
        ResultsError: The file cannot be read, is not JSON, or holds no benchmark result (an
            object with a ``machine`` object and a ``seconds`` object); the message names
            the file.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ResultsError(f"cannot read {path}: {getattr(e, 'strerror', None) or e}") from e
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ResultsError(f"{path} is not JSON: {e}") from e
    if not isinstance(data, dict):
        raise ResultsError(f"{path} is not a results file of viability bench: it holds a "
                           f"{type(data).__name__}, not an object")
    for key in ("machine", "seconds"):
        if not isinstance(data.get(key), dict):
            raise ResultsError(f"{path} is not a results file of viability bench: no "
                               f"'{key}' object")
    return data
