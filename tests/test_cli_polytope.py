"""``viability polytope``: the JSON keys, a certified polytope, bad input in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli.main import cli

RUN = CliRunner()

def test_polytope_cli_json_has_the_documented_keys_and_is_certified() -> None:
    res = RUN.invoke(cli, ["polytope", "--q-max", "1", "--v-max", "1", "--a-max", "5",
                           "--j-max", "500", "--facets", "12", "--period", "0.01", "--json"],
                     catch_exceptions=False)
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert {"A", "b", "vertices", "volume", "volume_ratio", "certified"} <= set(data)
    assert data["certified"] is True and 0 < data["volume_ratio"] < 1
    A, b, V = np.array(data["A"]), np.array(data["b"]), np.array(data["vertices"])
    assert A.shape[1] == 3 and (V @ A.T <= b + 1e-9).all()
    assert max(data["facets"]["upper"], data["facets"]["lower"]) <= 12

@pytest.mark.parametrize(("args", "message"), [
    (["--j-max", "-3", "--facets", "10"], "Error: Invalid value for '--j-max': j_max must be > 0, "
                                          "got -3.0"),
    (["--j-max", "3", "--j-min", "1", "--facets", "10"],
     "Error: Invalid value for '--j-min': j_min must be < 0, got 1.0"),
    (["--j-max", "500", "--facets", "2", "--period", "0.01"], "Error: facets must be at least"),
])
def test_polytope_cli_bad_input_exits_2_with_one_line(args: list[str], message: str) -> None:
    res = RUN.invoke(cli, ["polytope", "--q-max", "1", "--v-max", "1", "--a-max", "5", *args])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), res.output
