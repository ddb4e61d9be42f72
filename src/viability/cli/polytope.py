"""``viability polytope``: a certified viable polytope of one jerk-limited joint."""

from __future__ import annotations

import time

import click

from viability.cli.options import OPTION, check_finite, emit_json, joint_limit_options
from viability.errors import LimitsError
from viability.limits import JerkLimits

__all__ = ["polytope"]

#: Default sampling period [s]: the Franka Panda's 1 kHz.
DEFAULT_PERIOD = 0.001


def _limits(q_max: float, q_min: float | None, v_max: float, v_min: float | None, a_max: float,
            a_min: float | None, j_max: float, j_min: float | None) -> JerkLimits:
    try:
        return JerkLimits.from_bounds(q_max=q_max, v_max=v_max, a_max=a_max, j_max=j_max,
                                      q_min=q_min, v_min=v_min, a_min=a_min, j_min=j_min)
    except LimitsError as e:
        name = str(e).split(" ", 1)[0]
        hint = OPTION.get(name, "--" + name.replace("_", "-"))
        raise click.BadParameter(str(e), param_hint=f"'{hint}'") from e


@click.command()
@joint_limit_options
@click.option("--j-max", type=float, required=True, help="Upper jerk limit [rad/s^3].")
@click.option("--j-min", type=float, default=None,
              help="Lower jerk limit [rad/s^3] (default -j-max).")
@click.option("--facets", "-F", type=click.IntRange(1, 10_000), required=True,
              help="Budget of rows per position bound (the smallest member needs 6 to 17).")
@click.option("--period", type=click.FloatRange(min=0, min_open=True), default=None,
              help=f"Sampling period T [s] (default {DEFAULT_PERIOD:g}, the Panda's 1 kHz).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def polytope(q_max: float, q_min: float | None, v_max: float, v_min: float | None, a_max: float,
             a_min: float | None, j_max: float, j_min: float | None, facets: int,
             period: float | None, as_json: bool) -> None:
    """Certified viable polytope A [q, qd, qdd] <= b with at most FACETS rows per bound.

    The polytope is built and certified (exact vertex certificate, constant jerk over each
    period, bounds between samples included) for the sampling period T.
    """
    from viability.jerk import certify_polytope, polytope_for_facets

    lim = _limits(q_max, q_min, v_max, v_min, a_max, a_min, j_max, j_min)
    T = DEFAULT_PERIOD if period is None else period
    t0 = time.perf_counter()
    poly = polytope_for_facets(lim, facets, T)
    build = time.perf_counter() - t0
    cert = certify_polytope(poly, T)
    data = poly.to_dict()
    data.update(certified=cert.viable, certificate=cert.to_dict(), build_time_s=build)
    check_finite(data)
    if as_json:
        emit_json(data)
        return
    fc = data["facets"]
    click.echo(f"viable polytope for T = {T:g} s: {fc['upper']} + {fc['lower']} rows on the "
               f"position bounds, {fc['velocity_acceleration']} on (qd, qdd); "
               f"{'CERTIFIED' if cert.viable else 'NOT CERTIFIED'}")
    click.echo(f"  volume {data['volume']:.6g} rad^2/s^3   ratio to the maximal set "
               f"{data['volume_ratio']:.4f}   built in {build:.2f} s")
    click.echo("  A [q, qd, qdd] <= b:")
    for (aq, av, aa), bi in zip(data["A"], data["b"], strict=True):
        click.echo(f"    {aq:+.6f} q {av:+.6f} qd {aa:+.6f} qdd <= {bi:+.6f}")
