"""``viability polygon``: the optimal viable polygon of one joint."""

from __future__ import annotations

import time

import click

from viability.certify.scheme import INTEGRATIONS
from viability.cli.options import (
    check_finite,
    check_period,
    emit_json,
    joint_limit_options,
    limits_from_options,
    period_option,
)
from viability.sets import optimal_polygon
from viability.sets.polygon import MAX_SIDES

__all__ = ["polygon"]


@click.command()
@joint_limit_options
@click.option("--sides", "-H", type=click.IntRange(2, MAX_SIDES), required=True,
              help="Edges per bound h (h = 2 is Eq. 8).")
@period_option(None, "Sampling period T [s]: return a polygon certified for that T.")
@click.option("--integration", type=click.Choice(INTEGRATIONS), default=None,
              help="With --period: how the controller integrates, acceleration (constant per "
                   "period: MPC, acceleration-level QP) or velocity (q+ = q + T v+: pink, "
                   "mink)  [default: acceleration].")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def polygon(q_max: float, q_min: float | None, v_max: float, v_min: float | None, a_max: float,
            a_min: float | None, sides: int, period: float | None, integration: str | None,
            as_json: bool) -> None:
    """Optimal viable polygon with SIDES edges per bound, as A [q, qd] <= b.

    Without --period the polygon is the paper's (viable in continuous time); with it, the
    largest polygon of its family certified for the sampled joint (with --integration,
    for that integration scheme).
    """
    period = check_period(period)
    if integration is not None and period is None:
        raise click.UsageError("--integration needs --period (it says how a sampled "
                               "controller integrates)")
    scheme = integration or "acceleration"
    lim = limits_from_options(q_max, q_min, v_max, v_min, a_max, a_min)
    t0 = time.perf_counter()
    if period is None:
        poly = optimal_polygon(lim, sides)
    else:
        from viability.certify import sampled_polygon

        poly = sampled_polygon(lim, sides, period, integration=scheme)
    dt = time.perf_counter() - t0
    data = poly.to_dict()  # includes quarter_area_ratio
    data["solve_time_s"] = dt
    if period is not None:
        data["continuous_area"] = optimal_polygon(lim, sides).area
        data["integration"] = scheme
    check_finite(data)
    if as_json:
        emit_json(data)
        return
    click.echo(f"continuous-time viable polygon, h = {sides} edges per bound (not checked for "
               "a sampling period: add --period T)" if period is None else
               f"viable polygon for sampling period T = {period:g} s"
               f"{', velocity integration' if scheme == 'velocity' else ''}, h = {sides} edges "
               "per bound")
    click.echo(f"  area {data['area']:.6f} rad^2/s   quarter-area ratio "
               f"{data['quarter_area_ratio']:.4f}   solved in {dt * 1e6:.0f} us")
    click.echo("  A [q, qd] <= b:")
    for (aq, av), bi in zip(data["A"], data["b"], strict=True):
        click.echo(f"    {aq:+.6f} q {av:+.6f} qd <= {bi:+.6f}")
    click.echo("  vertices (counter-clockwise):")
    for q, v in data["vertices"]:
        click.echo(f"    ({q:+.6f}, {v:+.6f})")
