"""The lab wing: only the CLI reaches it, and the old paths of its modules warn and forward."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import viability

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(viability.__file__).parent
LAB = re.compile(r"^viability\.lab(\.|$)")

#: Old path, a name it had, the module that name lives in now.
OLD = [
    ("viability.sim", "trapezoid", "viability.lab.paper"),
    ("viability.sim", "run_all", "viability.lab.paper"),
    ("viability.sim.experiments", "run_experiment", "viability.lab.paper.experiments"),
    ("viability.sim.trajectory", "LineReference", "viability.lab.paper.trajectory"),
    ("viability.sim.loop", "LowLevelLoop", "viability.lab.paper.loop"),
    ("viability.sim.tables", "compute_tables", "viability.lab.paper.tables"),
    ("viability.sim.campaign", "run_campaign", "viability.lab.campaign"),
    ("viability.sim.campaign", "HUGE_WISH", "viability.lab.campaign"),
    ("viability.sim.ik_demo", "run_demo", "viability.lab.demos.ik"),
    ("viability.sim.jerk_demo", "run_variant", "viability.lab.demos.jerk"),
    ("viability.bench", "run_benchmarks", "viability.lab.bench"),
    ("viability.bench", "runner", "viability.lab.bench"),
    ("viability.report", "build_report", "viability.lab.paper.report"),
    ("viability.io.survey", "survey", "viability.lab.survey"),
    ("viability.io.survey", "example_robots", "viability.io"),
]


def _is_shim(tree: ast.Module) -> bool:
    return (ast.get_docstring(tree) or "").startswith("Deprecated alias")


def _lab_references(tree: ast.Module) -> set[str]:
    """Every import of the lab, and every string naming a lab module (a lazy import)."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            out.add(node.value)
    return {name for name in out if LAB.match(name)}


def test_only_the_cli_reaches_the_lab() -> None:
    reach = []
    for path in sorted(PACKAGE.rglob("*.py")):
        inside = path.relative_to(PACKAGE).parts[0]
        tree = ast.parse(path.read_text(encoding="utf-8"))
        if inside in ("lab", "cli") or _is_shim(tree):
            continue
        reach += [f"{path.relative_to(PACKAGE)}: {m}" for m in sorted(_lab_references(tree))]
    assert reach == []


def test_the_boundary_check_sees_imports_and_lazy_imports() -> None:
    tree = ast.parse("import viability.lab.bench\nfrom viability.lab.paper import run_all\n"
                     "def f():\n    importlib.import_module('viability.lab.survey')\n"
                     "from viability.laboratory import x\n")
    assert _lab_references(tree) == {"viability.lab.bench", "viability.lab.paper",
                                     "viability.lab.survey"}


@pytest.mark.parametrize(("old", "name", "new"), OLD)
def test_an_old_path_warns_naming_the_new_one_and_forwards(old: str, name: str, new: str) -> None:
    mod = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=re.escape(f"use {new}.{name}")):
        value = getattr(mod, name)
    assert value is getattr(importlib.import_module(new), name)


def test_the_old_import_statements_work() -> None:
    with pytest.warns(DeprecationWarning, match="viability.lab.campaign.one_step_run"):
        from viability.sim.campaign import one_step_run
    from viability.lab.campaign import one_step_run as new

    assert one_step_run is new
    import viability.sim.ik_demo as old_demo  # an old module, now an alias: its names warn

    with pytest.warns(DeprecationWarning, match="viability.lab.demos.ik.JOINTS"):
        assert old_demo.JOINTS == importlib.import_module("viability.lab.demos.ik").JOINTS
    with pytest.warns(DeprecationWarning, match="use viability.lab.bench.runner"):
        from viability.bench import runner
    assert runner is importlib.import_module("viability.lab.bench.runner")


OLD_MODULES = sorted({old for old, _, _ in OLD})


@pytest.mark.parametrize("old", OLD_MODULES)
def test_every_name_of_an_old_module_warns_and_is_the_object_at_its_new_path(old: str) -> None:
    mod = importlib.import_module(old)
    assert (mod.__doc__ or "").startswith("Deprecated alias"), old
    assert mod.__all__
    for name in mod.__all__:
        with pytest.warns(DeprecationWarning) as record:
            value = getattr(mod, name)
        new = re.match(rf"{re.escape(old)}\.{name} is deprecated; use (\S+)\.{name} ",
                       str(record[0].message))
        assert new is not None, str(record[0].message)
        assert value is getattr(importlib.import_module(new[1]), name)


@pytest.mark.parametrize("old", OLD_MODULES)
def test_an_old_module_knows_no_other_name_and_warns_nothing_for_it(old: str) -> None:
    mod = importlib.import_module(old)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
            getattr(mod, "no_such_name")  # noqa: B009


def test_importing_an_old_path_imports_nothing_of_the_lab() -> None:
    code = ("import sys, viability.sim, viability.sim.campaign, viability.bench, "
            "viability.report, viability.io.survey; "
            "print(sorted(m for m in sys.modules if m.startswith('viability.lab')))")
    run = subprocess.run([sys.executable, "-W", "error::DeprecationWarning", "-c", code],
                         capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]", run.stdout + run.stderr


def test_the_repository_itself_uses_no_old_path() -> None:
    old = re.compile(r"\b(?:from|import|python -m) viability\.(?:sim|bench|report|io\.survey)\b")
    files = [*sorted((ROOT / "src").rglob("*.py")), *sorted((ROOT / "tests").rglob("*.py")),
             *sorted((ROOT / "benchmarks").rglob("*.py")), ROOT / "README.md",
             *sorted((ROOT / "docs").rglob("*.md"))]
    aliases = {Path(__file__)} | {
        p for p in files if p.suffix == ".py" and _is_shim(ast.parse(p.read_text("utf-8")))}
    hits = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}" for p in files if p not in aliases
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if old.search(line)]
    assert hits == []


def test_the_old_campaign_module_still_runs_with_a_warning() -> None:
    run = subprocess.run([sys.executable, "-m", "viability.sim.campaign", "--help"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "Usage: viability campaign" in run.stdout
    assert "python -m viability.sim.campaign is deprecated; run viability campaign" in run.stderr
