"""``viability tables``: the paper's Tables 1–2 recomputed, beside the published values."""

from __future__ import annotations

import click

from viability.cli.options import emit_json
from viability.lab.paper.tables import compute_tables
from viability.paper import TABLE_COLUMNS

__all__ = ["tables"]


@click.command()
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def tables(as_json: bool) -> None:
    """Tables 1-2 (UR10 joint 1, q +-3.14, qd +-2.16, qdd +-6 and +-3)."""
    result = compute_tables()
    if as_json:
        emit_json({"tables": result})
        return
    for num, tab in enumerate(result, start=1):
        click.echo(f"Table {num}: area of P1 / area of Eq. 7, qdd_max = -qdd_min = "
                   f"{tab['a_max']:g} rad/s^2")
        head = "".join(f"{('h=' + c) if c.isdigit() else c:>9}" for c in TABLE_COLUMNS)
        click.echo(f"{'':>7}{head}")
        for row in ("ours", "paper", "diff"):
            fmt = "{:+9.4f}" if row == "diff" else "{:9.4f}"
            click.echo(f"{row:>7}" + "".join(fmt.format(tab[row][c]) for c in TABLE_COLUMNS))
        click.echo("")
