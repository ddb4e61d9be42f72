"""The public API: every name in every ``__all__`` resolves, and the layers only point down."""

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

import viability

MODULES = sorted(m.name for m in pkgutil.walk_packages(viability.__path__, "viability."))

#: Floor of each top-level subpackage/module; a module may import only from floors <= its own.
FLOOR = {"errors": 0, "_validate": 0, "limits": 1, "paper": 1, "sets": 2, "certify": 3,
         "io": 3, "mpc": 4, "integrations": 4, "sim": 5, "plots": 6, "report": 6, "cli": 6,
         "bench": 6}


@pytest.mark.parametrize("name", ["viability", *MODULES])
def test_every_exported_name_resolves(name: str) -> None:
    mod = importlib.import_module(name)
    for attr in getattr(mod, "__all__", []):
        assert hasattr(mod, attr), f"{name}.__all__ names {attr!r}, which does not exist"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        mod = node.module if isinstance(node, ast.ImportFrom) else None
        if mod and mod.startswith("viability."):
            out.add(mod.split(".")[1])
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[1] for a in node.names if a.name.startswith("viability.")}
    return out


def test_layers_only_import_downwards() -> None:
    root = Path(viability.__file__).parent
    bad = []
    for path in root.rglob("*.py"):
        rel = path.relative_to(root)
        top = rel.parts[0].removesuffix(".py")
        if top == "__init__":
            continue
        for dep in _imports(path):
            if FLOOR[dep] > FLOOR[top]:
                bad.append(f"{rel} imports viability.{dep}")
    assert bad == []


def test_core_never_imports_optional_extras() -> None:
    root = Path(viability.__file__).parent
    optional = {"matplotlib", "osqp", "click", "tqdm", "cvxpy", "casadi", "qpsolvers", "yaml"}
    for sub in ("limits.py", "errors.py", "sets", "certify"):
        for path in (root / sub).rglob("*.py") if (root / sub).is_dir() else [root / sub]:
            tree = ast.parse(path.read_text())
            names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                     for a in n.names}
            names |= {n.module.split(".")[0] for n in ast.walk(tree)
                      if isinstance(n, ast.ImportFrom) and n.module}
            assert not names & optional, f"{path.name} imports {names & optional}"
