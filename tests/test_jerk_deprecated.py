"""The old jerk paths (``viability.certify.jerk``, ``viability.sets.jerk``) for one release.

Each public name of each old module warns, naming its new path, and is the very object found
there; importing an old module warns nothing (only using a name does); nothing in the repository
imports an old path.
"""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: ``(old module, name) -> (new module, new name)`` for every name of the old ``__all__``.
MOVED: dict[tuple[str, str], tuple[str, str]] = {
    **{("viability.certify.jerk", n): ("viability.jerk", n) for n in (
        "FAMILY", "MIN_FACETS", "JerkCertificate", "JerkStepBounds", "JerkTolerance",
        "JerkWitness", "braking_jerk", "certify_polytope", "inside_polytope", "jerk_interval",
        "jerk_tolerance", "polytope_for_facets", "sampled_polytope")},
    ("viability.certify.jerk", "limit_intervals"): ("viability.jerk.intervals", "limit_intervals"),
    ("viability.certify.jerk", "step_maps"): ("viability.jerk.intervals", "step_maps"),
    # renamed: the old names meant other functions in viability.certify.intervals
    ("viability.certify.jerk", "offset_vertices"): ("viability.jerk.certificate",
                                                    "expanded_vertices"),
    ("viability.certify.jerk", "rows_interval"): ("viability.jerk.intervals", "landing_interval"),
    **{("viability.sets.jerk", n): ("viability.jerk", n) for n in (
        "JerkMaximalSet", "JerkPolytope", "dip_gain", "peak_gain", "profile_segments",
        "rest_profile", "stack_polytopes", "va_boundary")},
}
#: Names the old modules had without exporting them (imported there), forwarded too.
ALSO = [("viability.certify.jerk", "JerkLimits", "viability.limits"),
        ("viability.certify.jerk", "JerkPolytope", "viability.jerk"),
        ("viability.certify.jerk", "peak_gain", "viability.jerk.profile"),
        ("viability.certify.jerk", "REL_TOL", "viability.certify.tolerance"),
        ("viability.sets.jerk", "JerkLimits", "viability.limits")]


@pytest.mark.parametrize(("old", "name"), sorted(MOVED))
def test_each_old_name_warns_with_its_new_path_and_is_the_same_object(old: str, name: str
                                                                      ) -> None:
    new, new_name = MOVED[old, name]
    module = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=re.escape(f"use {new}.{new_name}")) as record:
        value = getattr(module, name)
    assert value is getattr(importlib.import_module(new), new_name)
    assert len(record) == 1 and record[0].filename == __file__  # it points at the caller


@pytest.mark.parametrize(("old", "name", "home"), ALSO)
def test_names_the_old_modules_imported_still_resolve(old: str, name: str, home: str) -> None:
    with pytest.warns(DeprecationWarning, match="is deprecated; use viability"):
        value = getattr(importlib.import_module(old), name)
    assert value is getattr(importlib.import_module(home), name)


def test_old_all_is_covered_and_from_import_statements_work() -> None:
    for old in ("viability.certify.jerk", "viability.sets.jerk"):
        module = importlib.import_module(old)
        assert set(module.__all__) == {n for o, n in MOVED if o == old}
        assert module.__doc__ is not None and module.__doc__.startswith("Deprecated alias")
    with pytest.warns(DeprecationWarning, match=r"^viability\.certify\.jerk\.sampled_polytope "
                                                r"is deprecated; use viability\.jerk\."
                                                r"sampled_polytope \(the old path goes"):
        from viability.certify.jerk import sampled_polytope
    from viability.jerk import sampled_polytope as new
    assert sampled_polytope is new


def test_importing_an_old_module_warns_nothing_and_unknown_names_raise() -> None:
    code = ("import warnings; warnings.simplefilter('error'); "
            "import viability.certify.jerk as c, viability.sets.jerk as s\n"
            "for m in (c, s):\n"
            "    try: m.no_such_name\n"
            "    except AttributeError as e: print(e)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert run.stdout.splitlines() == [
        "module 'viability.certify.jerk' has no attribute 'no_such_name'",
        "module 'viability.sets.jerk' has no attribute 'no_such_name'"]


def test_the_repository_itself_uses_no_old_path() -> None:
    old = re.compile(r"(from|import)\s+viability\.(certify|sets)\.jerk\b|"
                     r"from\s+viability\.(certify|sets)\s+import\s+[^\n]*\bjerk\b")
    files = [*(ROOT / "src").rglob("*.py"), *(ROOT / "tests").rglob("*.py"),
             *(ROOT / "benchmarks").rglob("*.py"), ROOT / "README.md",
             *(ROOT / "docs").rglob("*.md")]
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in files if p.name != "test_jerk_deprecated.py"
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if old.search(line)]
    assert hits == []


def test_the_new_package_imports_without_any_deprecation_warning() -> None:
    code = ("import warnings; warnings.simplefilter('error', DeprecationWarning)\n"
            "import viability.jerk, viability.mpc, viability.lab.bench.jerk\n"
            "import viability.lab.demos.jerk\n"
            "import viability.cli.polytope, viability.io")
    subprocess.run([sys.executable, "-c", code], check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        importlib.import_module("viability.jerk")
