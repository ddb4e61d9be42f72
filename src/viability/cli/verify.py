"""``viability verify``: certify a polygon for a sampling period (or for continuous time).

Either build the polygon from the limits (``--sides H``: the continuous-time optimal polygon,
built four round-off allowances inside the limits as it would be handed to a controller, or
with ``--sampled`` the one certified for the period) or read one (``--from FILE.json``, as
written by ``viability polygon --json``: keys ``A`` and ``b``, optionally ``vertices``,
``limits`` and ``period``). A file's limits and period are used unless the flags override
them (each limit flag replaces its own field), and likewise its ``integration`` (``--integration``:
``acceleration``, constant acceleration over a period, for an MPC or an acceleration-level QP;
``velocity``, ``q⁺ = q + T v⁺``, for pink and mink). Vertices and edges are numbered as in the
file: vertex 0 is the file's first vertex (without ``vertices``, the first vertex of the edge
on ``A``'s first row), counter-clockwise.

The certificate is the one with the round-off allowance (``--tol``, relative; see
:mod:`viability.certify.tolerance`); ``--tol 0`` gives the exact, mathematical check. A polygon
that passes only the exact check is reported as not viable, with a line saying so.

Exit status: 0 viable, 1 not viable (the witness is printed), 2 bad input (one line naming the
culprit).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import click
import numpy as np
from numpy.typing import NDArray

from viability.certify.scheme import INTEGRATIONS
from viability.cli.options import (
    OPTION,
    check_period,
    emit_json,
    limits_from_options,
    optional_joint_limit_options,
    override_limits,
    period_option,
)
from viability.errors import SetError, ViabilityError
from viability.limits import FIELDS, JointLimits
from viability.sets import ConvexPolygon, optimal_polygon
from viability.sets.polygon import MAX_SIDES

__all__ = ["verify"]

#: Largest ``--from`` file read [bytes] (a polygon of MAX_SIDES edges per bound is ~0.5 MB).
MAX_FILE_BYTES = 16 * 2**20
#: Default sampling period [s] when neither ``--period`` nor the file gives one.
DEFAULT_PERIOD = 0.008


@dataclasses.dataclass(frozen=True)
class PolygonFile:
    """What a ``--from`` file holds.

    Attributes:
        polygon: The polygon ``A x <= b``, its vertices numbered as the file's.
        limits: The file's ``limits`` object (the six fields), or None.
        period: The file's ``period`` [s] (None when absent or null).
        integration: The file's ``integration`` scheme (None when absent or null).
    """

    polygon: ConvexPolygon
    limits: dict[str, float] | None
    period: float | None
    integration: str | None = None


def _reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name}")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _text(raw: bytes, where: str) -> str:
    """Decode the file as UTF-8 (a UTF-8 byte-order mark is allowed)."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in raw:
        raise SetError(f"{where}: not UTF-8 text (binary or UTF-16 data); JSON files must be "
                       "UTF-8")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise SetError(f"{where}: not UTF-8 text (byte 0x{raw[e.start]:02x} at offset "
                       f"{e.start}); JSON files must be UTF-8") from e


def _read(path: str, where: str) -> Any:
    try:
        with Path(path).open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise SetError(f"{where}: cannot read the file ({e.strerror or e})") from e
    if len(raw) > MAX_FILE_BYTES:
        raise SetError(f"{where}: larger than {MAX_FILE_BYTES // 2**20} MiB, not a polygon "
                       "file")
    text = _text(raw, where)
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except RecursionError as e:
        raise SetError(f"{where}: not valid JSON (nested too deeply)") from e
    except ValueError as e:
        raise SetError(f"{where}: not valid JSON ({e})") from e


def _array(data: dict[str, Any], key: str, where: str) -> NDArray[np.float64]:
    """``data[key]`` as a float array: nested lists of JSON numbers only (no strings, booleans)."""
    value = data[key]
    stack = [value]
    while stack:
        x = stack.pop()
        if isinstance(x, list):
            stack.extend(x)
        elif not _is_number(x):
            raise SetError(f"{where}: {key} must be an array of numbers")
    if not isinstance(value, list):
        raise SetError(f"{where}: {key} must be an array of numbers")
    try:
        arr = np.array(value, dtype=float)
    except ValueError as e:
        raise SetError(f"{where}: {key} must be a rectangular array, got rows of different "
                       "lengths") from e
    except OverflowError as e:
        raise SetError(f"{where}: {key} must hold finite numbers only") from e
    if not np.isfinite(arr).all():
        raise SetError(f"{where}: {key} must hold finite numbers only")
    return arr


def _limits(data: dict[str, Any], where: str) -> dict[str, float] | None:
    lim = data.get("limits")
    if lim is None:
        return None
    bad = list(FIELDS) if not isinstance(lim, dict) else [
        f for f in FIELDS if not (_is_number(lim.get(f)) and math.isfinite(lim[f]))]
    if bad:
        raise SetError(f"{where}: limits must be an object of finite numbers "
                       f"{', '.join(FIELDS)}; bad or missing: {', '.join(bad)}")
    fields = {f: float(lim[f]) for f in FIELDS}
    try:
        JointLimits.from_dict(fields)
    except ViabilityError as e:
        raise SetError(f"{where}: limits: {e}") from e
    return fields


def _period(data: dict[str, Any], where: str) -> float | None:
    T = data.get("period")
    if T is not None and not (_is_number(T) and math.isfinite(T) and T > 0):
        raise SetError(f"{where}: period must be a number > 0 or null, got {T!r}")
    return None if T is None else float(T)


def _integration(data: dict[str, Any], where: str) -> str | None:
    scheme = data.get("integration")
    if scheme is not None and scheme not in INTEGRATIONS:
        raise SetError(f"{where}: integration must be one of {', '.join(INTEGRATIONS)} or "
                       f"null, got {scheme!r}")
    return None if scheme is None else str(scheme)


def _roll(poly: ConvexPolygon, k: int) -> ConvexPolygon:
    """``poly`` renumbered so that its vertex ``k`` (and edge ``k``, which starts there) is 0."""
    return ConvexPolygon(A=np.roll(poly.A, -k, axis=0), b=np.roll(poly.b, -k),
                         vertices=np.roll(poly.vertices, -k, axis=0))


def _as_in_file(poly: ConvexPolygon, data: dict[str, Any], A: NDArray[np.float64],
                b: NDArray[np.float64], where: str) -> ConvexPolygon:
    """Number the vertices as the file does, checking its ``vertices`` against ``A x <= b``."""
    if "vertices" not in data:
        norm = float(np.linalg.norm(A[0]))
        gap = np.linalg.norm(poly.A - A[0] / norm, axis=1) + np.abs(poly.b - b[0] / norm)
        return _roll(poly, int(np.argmin(gap)))
    verts = _array(data, "vertices", where)
    if verts.shape != poly.vertices.shape:
        raise SetError(f"{where}: vertices must be the {len(poly.vertices)} vertices of "
                       f"A x <= b, shape ({len(poly.vertices)}, 2), got shape {verts.shape}")
    out = _roll(poly, int(np.argmin(np.linalg.norm(poly.vertices - verts[0], axis=1))))
    scale = max(1.0, float(np.abs(out.vertices).max()))
    if np.abs(verts - out.vertices).max() > 1e-6 * scale:
        raise SetError(f"{where}: vertices do not match A x <= b (expected its vertices "
                       "counter-clockwise, as 'viability polygon --json' writes them)")
    return out


def load_polygon(path: str) -> PolygonFile:
    """Read a polygon file (``A`` (m, 2), ``b`` (m,), optional ``vertices``, limits, period).

    Raises:
        SetError: Naming the file and what is wrong (unreadable, not UTF-8, not JSON, missing
            key, wrong type or shape, non-finite number, empty/unbounded set, vertices that do
            not match ``A x <= b``, bad limits or period).
    """
    where = f"--from {path}"
    data = _read(path, where)
    if not isinstance(data, dict):
        raise SetError(f"{where}: expected a JSON object with keys A and b, "
                       f"got {type(data).__name__}")
    missing = [k for k in ("A", "b") if k not in data]
    if missing:
        raise SetError(f"{where}: missing key {' and '.join(missing)} "
                       "(expected the output of 'viability polygon --json')")
    A, b = _array(data, "A", where), _array(data, "b", where)
    if A.ndim != 2 or A.shape[1:] != (2,) or b.shape != (len(A),) or len(A) < 3:
        raise SetError(f"{where}: A must have shape (m, 2) with m >= 3 and b shape (m,), "
                       f"got A {A.shape} and b {b.shape}")
    try:
        poly = ConvexPolygon.from_halfplanes(A, b)
    except SetError as e:
        raise SetError(f"{where}: {e}") from e
    return PolygonFile(_as_in_file(poly, data, A, b, where), _limits(data, where),
                       _period(data, where), _integration(data, where))


def _build(lim: JointLimits, sides: int, sampled: bool, period: float | None, tol: float,
           integration: str = "acceleration") -> tuple[ConvexPolygon, str]:
    """Our polygon: the paper's (4 allowances inside the limits), or the sampled one."""
    from viability.certify import joint_tolerance, sampled_polygon
    from viability.certify.tolerance import SHRINK

    if not sampled:
        what = f"continuous-time optimal polygon, h = {sides}"
        if period is None or tol == 0:
            return optimal_polygon(lim, sides), what
        inner = joint_tolerance(lim, period, tol).inset(lim, SHRINK)
        return optimal_polygon(inner, sides), what + " (4 round-off allowances inside)"
    if period is None:
        raise click.UsageError("--sampled needs a period; it cannot be used with --continuous")
    return (sampled_polygon(lim, sides, period, tol=tol, integration=integration),
            f"sampled polygon, h = {sides}")


def _resolve_limits(given: dict[str, float | None], loaded: PolygonFile | None) -> JointLimits:
    if loaded is not None and loaded.limits is not None:
        return override_limits(loaded.limits, **given)
    q_max, v_max, a_max = given["q_max"], given["v_max"], given["a_max"]
    if q_max is None or v_max is None or a_max is None:
        names = [f"'{OPTION[f]}'" for f in ("q_max", "v_max", "a_max") if given[f] is None]
        where = "" if loaded is None else " (the file has no limits)"
        raise click.UsageError(f"Missing option {', '.join(names)}{where}.")
    return limits_from_options(q_max, given["q_min"], v_max, given["v_min"], a_max,
                               given["a_min"])


def _resolve_period(period: float | None, continuous: bool, loaded: PolygonFile | None
                    ) -> float | None:
    if continuous:
        return None
    if period is None:
        return loaded.period if loaded is not None and loaded.period else DEFAULT_PERIOD
    return check_period(period)


@click.command()
@optional_joint_limit_options
@click.option("--sides", "-H", type=click.IntRange(2, MAX_SIDES), default=None,
              help="Verify the optimal polygon with H edges per bound.")
@click.option("--from", "source", type=str, default=None, metavar="FILE.json",
              help="Verify the polygon A [q, qd] <= b read from 'viability polygon --json' "
                   "(its limits and period are used unless flags override them).")
@period_option(None, "Sampling period T [s]  [default: the file's, else 0.008].")
@click.option("--continuous", is_flag=True,
              help="Check continuous-time viability (Nagumo) instead of a period.")
@click.option("--sampled", is_flag=True,
              help="With --sides: verify the polygon built for the period (as 'polygon "
                   "--period T').")
@click.option("--integration", type=click.Choice(INTEGRATIONS), default=None,
              help="How the controller integrates: acceleration (constant per period: MPC, "
                   "acceleration-level QP) or velocity (q+ = q + T v+: pink, mink)  "
                   "[default: the file's, else acceleration].")
@click.option("--tol", type=click.FloatRange(0.0, 1e-3), default=1e-9, show_default=True,
              help="Relative tolerance of the round-off allowance; 0 makes the check exact "
                   "(the mathematical statement, with no room for round-off).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.pass_context
def verify(ctx: click.Context, q_max: float | None, q_min: float | None, v_max: float | None,
           v_min: float | None, a_max: float | None, a_min: float | None, sides: int | None,
           source: str | None, period: float | None, continuous: bool, sampled: bool,
           integration: str | None, tol: float, as_json: bool) -> None:
    """Certify a polygon for the sampled joint; exit 0 viable, 1 not viable, 2 bad input."""
    from viability.certify import certify_polygon

    if (sides is None) == (source is None):
        raise click.UsageError("give exactly one of --sides H or --from FILE.json")
    if source is not None and sampled:
        raise click.UsageError("--sampled builds a polygon; it cannot be used with --from")
    given = {"q_max": q_max, "q_min": q_min, "v_max": v_max, "v_min": v_min, "a_max": a_max,
             "a_min": a_min}
    loaded = None if source is None else load_polygon(source)
    lim = _resolve_limits(given, loaded)
    T = _resolve_period(period, continuous, loaded)
    if continuous and integration is not None:
        raise click.UsageError("--integration applies to a sampling period; it cannot be used "
                               "with --continuous")
    scheme = integration or (loaded.integration if loaded is not None else None) or (
        "acceleration")
    if loaded is not None:
        poly, what = loaded.polygon, str(source)
    else:
        assert sides is not None  # exactly one of --sides and --from, checked above
        poly, what = _build(lim, sides, sampled, T, tol, scheme)
    cert = certify_polygon(poly, lim, T, tol, integration=scheme)
    exact = (cert.viable if T is None or tol == 0.0
             else certify_polygon(poly, lim, T, 0.0, integration=scheme).viable)
    if as_json:
        data: dict[str, Any] = cert.to_dict()
        data.update(source=what, limits=lim.to_dict(), area=poly.area,
                    vertices=poly.vertices.tolist(), exactly_viable=exact)
        emit_json(data)
    else:
        click.echo(f"{what}: {poly.n_edges} edges, area {poly.area:.6g} rad^2/s")
        click.echo(str(cert))
        if exact and not cert.viable:
            click.echo("  exactly viable (--tol 0), but with no room for round-off: a closed "
                       "loop in floating point can leave it; keep it a few allowances inside "
                       "the limits (as --sampled does)")
    ctx.exit(0 if cert.viable else 1)
