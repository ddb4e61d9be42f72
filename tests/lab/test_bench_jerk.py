"""The jerk benchmark part (viability.lab.bench.jerk): a member measured, markdown formatted."""

from __future__ import annotations


def test_bench_part_measures_a_member_and_formats_markdown(monkeypatch) -> None:
    from viability.lab.bench import jerk as bench

    short = {k: v for k, v in bench.CASES.items() if k.startswith("short")}
    monkeypatch.setattr(bench, "CASES", short)
    rows = bench.bench_volume(((2, 1),))
    assert [r["case"] for r in rows] == list(short) and all(r["certified"] for r in rows)
    demo = [{"scenario": "ramp", **bench.run_variant("box", duration=0.05).to_dict()}]
    lines = bench.format_jerk({"volume": rows, "ruckig": {"error": "x"}, "klimits": {"error": "x"},
                               "demo": demo})
    assert lines[0].startswith("| case | sides | rings | facets/bound") and "| ramp | box |" in \
        lines[-1]
