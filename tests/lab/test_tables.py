"""Tables 1–2 of the paper: every entry matched within 5e-5 or exceeded."""

import pytest

from viability.lab.paper.tables import compute_tables
from viability.paper import TABLE_COLUMNS, TABLES

TABLES_OURS = compute_tables()


@pytest.mark.parametrize("tab", TABLES_OURS, ids=lambda t: f"a_max={t['a_max']}")
def test_every_entry_matches_the_paper_or_exceeds_it(tab):
    for col in TABLE_COLUMNS:
        assert tab["ours"][col] >= tab["paper"][col] - 5e-5, col


def test_exceeding_entries_are_exactly_the_ones_listed_in_the_readme():
    exceed = {(t["a_max"], c): round(t["diff"][c], 4) for t in TABLES_OURS
              for c in TABLE_COLUMNS if t["diff"][c] > 5e-5}
    assert exceed == {(6.0, "9"): 0.0003, (6.0, "10"): 0.0009, (6.0, "11"): 0.0014,
                      (3.0, "7"): 0.0049, (3.0, "11"): 0.0015}


def test_tables_have_the_papers_columns_and_eq7_is_one():
    assert [t["a_max"] for t in TABLES_OURS] == list(TABLES)
    for t in TABLES_OURS:
        assert list(t["ours"]) == list(TABLE_COLUMNS)
        assert t["ours"]["eq7"] == 1.0
