"""The front door: the README, the documentation site and the words a user reads.

The code blocks of the README and of every ``docs/*.md`` page run as doctests (pytest's
``--doctest-glob='*.md'`` over the ``README.md`` and ``docs`` test paths); this module checks the
rest: the site builds with warnings as errors, the README stays short and its quick start true,
the layout table is the one the imports draw, and no word of the project's tracker reaches a user.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import viability

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
PACKAGE = Path(viability.__file__).parent

#: Words of the project's issue tracker, which mean nothing to a user.
TRACKER = re.compile(r"\bissues?\s*#?\d|\(issue\b|\bthe issue\b|\bissue's|\bmoonshot\b", re.I)


def _user_texts() -> list[Path]:
    return [README, *sorted(DOCS.rglob("*.md")), *sorted(PACKAGE.rglob("*.py"))]


def test_no_tracker_words_where_a_user_reads() -> None:
    hits = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}"
            for p in _user_texts()
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if TRACKER.search(line)]
    assert hits == []


def test_the_tracker_pattern_catches_what_it_is_for() -> None:
    for bad in ("Targets (issue 10):", "the moonshot", "as the issue states them",
                "the issue's reproducers", "see issues #12"):
        assert TRACKER.search(bad), bad
    for fine in ("a known OSQP behaviour (osqp/osqp#785)", "no issue here", "issued"):
        assert not TRACKER.search(fine), fine


def test_readme_is_a_front_door() -> None:
    text = README.read_text(encoding="utf-8")
    lines = text.splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines"
    assert "## Contents" in text
    for anchor in re.findall(r"\]\(#([^)]+)\)", text):
        headings = [_anchor(h) for h in re.findall(r"(?m)^#{2,3} (.+)$", text)]
        assert anchor in headings, f"contents link #{anchor} has no heading"
    for link in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / link).exists(), f"README links to missing {link}"


def _anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    kept = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return kept.replace(" ", "-")


def test_quick_start_has_two_commands_and_ci_runs_the_second() -> None:
    text = README.read_text(encoding="utf-8")
    block = text.split("## Quick start", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    commands = [c for c in block.splitlines() if c.strip()]
    assert len(commands) == 2
    assert "reproduce" in commands[0]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert commands[1] in ci.splitlines()


def _layout_table(text: str) -> dict[str, int]:
    """``{top-level module: floor}`` from a Markdown table ``| floor | package | what |``."""
    body = text.split("| floor | package | what |", 1)[1].split("\n\n", 1)[0]
    floors: dict[str, int] = {}
    for row in body.splitlines()[2:]:
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        for name in re.findall(r"`([\w.]+)`", cells[1]):
            floors[name.removeprefix("viability.")] = int(cells[0])
    return floors


def _imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names = ([node.module] if isinstance(node, ast.ImportFrom) and node.module and
                 not node.level else
                 [a.name for a in node.names] if isinstance(node, ast.Import) else [])
        out |= {n.split(".")[1] for n in names if n.startswith("viability.")}
    return out


def test_layout_tables_agree_and_cover_every_module() -> None:
    readme = _layout_table(README.read_text(encoding="utf-8"))
    assert _layout_table((DOCS / "layout.md").read_text(encoding="utf-8")) == readme
    tops = {p.name.removesuffix(".py") for p in PACKAGE.iterdir()
            if (p.suffix == ".py" or (p / "__init__.py").exists())
            and not p.name.startswith("_")}
    assert tops == set(readme), f"table and package differ: {tops ^ set(readme)}"


def _is_deprecated_alias(path: Path) -> bool:
    """Whether the module's docstring starts with "Deprecated alias" (it imports upward)."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
    return doc is not None and doc.startswith("Deprecated alias")


def test_layout_table_is_what_the_imports_draw() -> None:
    floors = _layout_table(README.read_text(encoding="utf-8"))
    up = []
    for path in PACKAGE.rglob("*.py"):
        top = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
        if top.startswith("_"):
            continue
        if _is_deprecated_alias(path):  # an old path forwarding to its new home, by design
            continue
        for dep in _imports(path) - {top}:
            # Private helpers (``_validate``) sit on the ground floor, below every package.
            if floors.get(dep, 0) > floors[top]:
                up.append(f"{path.relative_to(PACKAGE)} (floor {floors[top]}) imports "
                          f"viability.{dep} (floor {floors[dep]})")
    assert up == []


@pytest.mark.slow
def test_documentation_site_builds_with_warnings_as_errors(tmp_path: Path) -> None:
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                          "--site-dir", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True,
                         env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert run.returncode == 0, run.stdout + run.stderr
    assert (tmp_path / "site" / "api" / "certify" / "index.html").exists()
