"""JSON and NPZ files of constraints that load back (schemas: :mod:`viability.io.export`)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.errors import DescriptionError
from viability.io.exported import SCHEMA, Constraints, ExportedConstraints, as_arrays
from viability.limits import FIELDS

__all__ = ["load_json", "load_npz", "save_json", "save_npz"]


def _finite(obj: Any) -> Any:
    """Replace non-finite floats by None, recursively (JSON has no inf/nan)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.generic):
        return _finite(obj.item())
    return obj


def _document(constraints: Constraints) -> dict[str, Any]:
    to_dict = getattr(constraints, "to_dict", None)
    if to_dict is not None:
        doc = dict(to_dict())
    else:
        doc = {}
    A, b = as_arrays(constraints)
    doc.update(A=A.tolist(), b=b.tolist())
    if "names" not in doc and doc.get("joints"):
        doc["names"] = [j.get("name", f"joint{i + 1}") for i, j in enumerate(doc["joints"])]
    doc.setdefault("schema", SCHEMA)
    return dict(_finite(doc))


def save_json(constraints: Constraints, path: str | Path | None = None) -> str:
    """The constraints as a JSON document (schema: :mod:`viability.io.export`); written to ``path``.

    Args:
        constraints: Any constraints object (see :mod:`viability.io.export`).
        path: File to write, or None to only return the text.

    Returns:
        The JSON text.
    """
    text = json.dumps(_document(constraints), indent=2, allow_nan=False)
    if path is not None:
        Path(path).write_text(text + "\n", encoding="utf-8")
    return text


def load_json(path: str | Path) -> ExportedConstraints:
    """Read a file written by :func:`save_json` (or ``viability robot --json``)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise DescriptionError(f"constraints file not found: {p}") from e
    except (OSError, json.JSONDecodeError) as e:
        raise DescriptionError(f"{p}: cannot read constraints JSON: {e}") from e
    return ExportedConstraints.from_dict(data)


def _joint_arrays(doc: dict[str, Any], n: int) -> dict[str, NDArray[Any]]:
    joints = doc.get("joints") or [{} for _ in range(n)]
    lim = np.full((n, 6), np.nan)
    for i, j in enumerate(joints):
        for c, f in enumerate(FIELDS):
            val = (j.get("limits") or {}).get(f)
            lim[i, c] = np.nan if val is None else float(val)
    return {"types": np.array([str(j.get("type", "")) for j in joints], dtype=str),
            "limits": lim,
            "certified": np.array([bool(j.get("certified", False)) for j in joints])}


def save_npz(constraints: Constraints, path: str | Path) -> None:
    """Write the constraints as an ``.npz`` archive at ``path``.

    The schema is in :mod:`viability.io.export`. The file is written exactly at ``path`` (no
    ``.npz`` suffix is appended).
    """
    doc = _document(constraints)
    back = ExportedConstraints.from_dict(doc)
    meta = {k: v for k, v in doc.items() if k not in ("A", "b")}
    period = doc.get("period")
    arrays: dict[str, Any] = {
        "A": back.A, "b": back.b, "names": np.array(back.names, dtype=str),
        "rows": np.array([[r.start, r.stop] for r in back.rows], dtype=np.int64).reshape(-1, 2),
        **_joint_arrays(doc, back.n),
        "period": np.float64(np.nan if period is None else period),
        "sides": np.int64(doc.get("sides") or -1),
        "schema": np.array(str(doc.get("schema", SCHEMA))),
        "state_order": np.array(str(doc.get("state_order", ""))),
        "metadata": np.array(json.dumps(meta, allow_nan=False)),
    }
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def load_npz(path: str | Path) -> ExportedConstraints:
    """Read a file written by :func:`save_npz` (no pickle is loaded)."""
    p = Path(path)
    if not p.is_file():
        raise DescriptionError(f"constraints file not found: {p}")
    try:
        with np.load(p, allow_pickle=False) as z:
            A, b = np.array(z["A"]), np.array(z["b"])
            meta = json.loads(str(z["metadata"])) if "metadata" in z.files else {}
    except (OSError, ValueError, KeyError) as e:
        raise DescriptionError(f"{p}: cannot read constraints NPZ: {e}") from e
    return ExportedConstraints.from_dict({**meta, "A": A.tolist(), "b": b.tolist()})
