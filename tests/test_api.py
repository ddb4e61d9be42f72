"""The public API: every name in every ``__all__`` resolves; the core imports no optional extra.

The floors of the layout are checked against the README's table in ``test_docs.py``.
"""

import ast
import importlib
import pkgutil
import warnings
from pathlib import Path

import pytest

import viability

MODULES = sorted(m.name for m in pkgutil.walk_packages(viability.__path__, "viability."))

@pytest.mark.parametrize("name", ["viability", *MODULES])
def test_every_exported_name_resolves(name: str) -> None:
    mod = importlib.import_module(name)
    # a deprecated alias warns on every name it forwards (tests/test_jerk_deprecated.py)
    deprecated = (mod.__doc__ or "").startswith("Deprecated alias")
    with warnings.catch_warnings():
        if deprecated:
            warnings.simplefilter("ignore", DeprecationWarning)
        for attr in getattr(mod, "__all__", []):
            assert hasattr(mod, attr), f"{name}.__all__ names {attr!r}, which does not exist"


def test_core_never_imports_optional_extras() -> None:
    root = Path(viability.__file__).parent
    optional = {"matplotlib", "osqp", "click", "tqdm", "cvxpy", "casadi", "qpsolvers", "yaml"}
    for sub in ("limits", "errors.py", "sets", "certify", "jerk"):
        for path in (root / sub).rglob("*.py") if (root / sub).is_dir() else [root / sub]:
            tree = ast.parse(path.read_text())
            names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                     for a in n.names}
            names |= {n.module.split(".")[0] for n in ast.walk(tree)
                      if isinstance(n, ast.ImportFrom) and n.module}
            assert not names & optional, f"{path.name} imports {names & optional}"
