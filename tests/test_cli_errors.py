"""Every bad input to the command line ends as one line ``Error: …`` and exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from viability.cli import options
from viability.cli.main import cli

UR10 = ["--q-max", "3.14", "--v-max", "2.16", "--a-max", "6"]


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    return res.exit_code, res.stdout, res.stderr


def strict_json(text: str) -> object:
    def reject(name: str) -> float:
        raise ValueError(f"non-finite {name} in JSON")

    return json.loads(text, parse_constant=reject)


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    f = tmp_path / "FILE"
    f.write_text("not a directory")
    return f


def test_usage_errors_are_one_line_without_usage_and_try() -> None:
    assert run("polygon", "--sides", "3") == (2, "", "Error: Missing option '--q-max'.\n")
    assert run("nosuch") == (2, "", "Error: No such command 'nosuch'.\n")
    code, out, err = run("--bogus")  # click's wording of this one varies between versions
    assert (code, out) == (2, "") and err.startswith("Error: No such option") and "--bogus" in err
    assert len(err.splitlines()) == 1


def test_reproduce_into_a_path_under_a_file_is_one_line(a_file: Path) -> None:
    code, out, err = run("reproduce", "--out", str(a_file / "sub"), "--quick")
    assert (code, out) == (2, "")
    assert err == (f"Error: Invalid value for '--out': cannot create directory {a_file / 'sub'}: "
                   f"{a_file} is a file\n")


def test_plot_into_a_path_under_a_file_is_one_line(a_file: Path) -> None:
    code, out, err = run("plot", *UR10, "--out", str(a_file / "x.png"))
    assert (code, out) == (2, "")
    assert err == (f"Error: Invalid value for '--out': cannot create directory {a_file}: "
                   f"{a_file} is a file\n")


def test_plot_unsupported_format_is_one_line_listing_the_known_ones(tmp_path: Path) -> None:
    out = tmp_path / "x.xyz"
    code, _, err = run("plot", *UR10, "--out", str(out))
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith(f"Error: Invalid value for '--out': unsupported format '.xyz' of {out}; "
                          "use one of .")
    assert ".png" in err and ".pdf" in err and not out.exists()


def test_plot_without_suffix_writes_exactly_that_file_as_png(tmp_path: Path) -> None:
    out = tmp_path / "noext"
    code, stdout, _ = run("plot", *UR10, "--out", str(out))
    assert (code, stdout) == (0, f"wrote {out} (PNG)\n")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "noext.png").exists()


def test_plot_suffix_picks_the_format(tmp_path: Path) -> None:
    out = tmp_path / "sets.PDF"
    assert run("plot", *UR10, "--out", str(out))[:2] == (0, f"wrote {out} (PDF)\n")
    assert out.read_bytes()[:5] == b"%PDF-"


@pytest.mark.parametrize("limits", [
    ["--q-max", "1e308", "--q-min", "-1e308", "--v-max", "1", "--a-max", "1"],
    ["--q-max", "1e-300", "--v-max", "1e300", "--a-max", "1e-300"],
])
@pytest.mark.parametrize("fmt", [[], ["--json"]])
def test_extreme_limits_give_one_line_and_never_inf(limits: list[str], fmt: list[str]) -> None:
    code, out, err = run("polygon", *limits, "--sides", "3", *fmt)
    assert (code, out) == (2, "")
    assert len(err.splitlines()) == 1 and err.startswith("Error: ")
    assert "--q-max" in err


def test_an_overflow_inside_a_command_names_the_limits_given(monkeypatch: pytest.MonkeyPatch
                                                             ) -> None:
    import viability.cli.polygon as cmd

    def overflow(*_args: object) -> None:
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(cmd, "optimal_polygon", overflow)
    code, out, err = run("polygon", "--q-max", "2", "--v-max", "1e-3", "--a-max", "4",
                         "--sides", "3")
    assert (code, out) == (2, "")
    assert err == ("Error: --q-max 2, --v-max 0.001, --a-max 4: out of the range double "
                   "precision can handle (float division by zero)\n")


def test_a_result_with_inf_is_refused_in_text_and_json(monkeypatch: pytest.MonkeyPatch) -> None:
    import viability.cli.polygon as cmd
    from viability.sets import optimal_polygon

    class Huge:
        def __init__(self, *args: object) -> None:
            self.poly = optimal_polygon(*args)  # type: ignore[arg-type]

        def to_dict(self) -> dict[str, object]:
            return {**self.poly.to_dict(), "area": float("inf")}

    monkeypatch.setattr(cmd, "optimal_polygon", Huge)
    for fmt in ([], ["--json"]):
        code, out, err = run("polygon", *UR10, "--sides", "3", *fmt)
        assert (code, out) == (2, "")
        assert err == ("Error: --q-max 3.14, --v-max 2.16, --a-max 6: out of the range double "
                       "precision can handle (area = inf)\n")


def test_emit_json_refuses_non_finite_numbers() -> None:
    @click.command()
    def dump() -> None:
        options.emit_json({"ok": 1.0, "rows": [[0.0, float("nan")]]})

    res = CliRunner().invoke(dump, [])
    assert (res.exit_code, res.stdout) == (2, "")
    assert res.stderr == ("Error: cannot write strict JSON: rows[0][1] = nan is not a finite "
                          "number\n")


def test_polygon_json_is_strict_json() -> None:
    code, out, _ = run("polygon", *UR10, "--sides", "4", "--period", "0.008", "--json")
    assert code == 0 and isinstance(strict_json(out), dict)


def test_polygon_without_period_says_continuous_time() -> None:
    code, out, _ = run("polygon", "--q-max", "1", "--v-max", "0.05", "--a-max", "20",
                       "--sides", "4")
    assert code == 0
    assert out.splitlines()[0] == ("continuous-time viable polygon, h = 4 edges per bound "
                                   "(not checked for a sampling period: add --period T)")
    # ... and that polygon indeed fails at 8 ms:
    assert run("verify", "--q-max", "1", "--v-max", "0.05", "--a-max", "20", "--sides", "4")[0] == 1


def test_polygon_with_period_says_which() -> None:
    code, out, _ = run("polygon", *UR10, "--sides", "4", "--period", "0.008")
    assert code == 0
    assert out.splitlines()[0] == ("viable polygon for sampling period T = 0.008 s, h = 4 edges "
                                   "per bound")
