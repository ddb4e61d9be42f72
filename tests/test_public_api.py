"""The public face: a short top level, honest ``__all__`` lists, old paths that warn, backends.

Names that left a package's API keep working from their old path for one release, with a
DeprecationWarning naming their home, and return the very same object; the repository itself
never uses an old path.
"""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys
import types
import warnings
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
import pytest

import viability
from viability.errors import SetError, SolverError

MODULES = sorted(m.name for m in pkgutil.walk_packages(viability.__path__, "viability."))

#: (old module, name, home module) of every name that moved.
MOVED = [
    *(("viability", n, "viability.certify") for n in
      ("Certificate", "admissible_interval", "braking_acceleration")),
    *(("viability", n, "viability.sets") for n in
      ("ConvexPolygon", "MaximalSet", "StackedConstraints", "ViablePolygon", "linear_set",
       "robot_polygons", "stack")),
    *(("viability", n, "viability.errors") for n in ("LimitsError", "SetError", "SolverError")),
    ("viability.certify", "chain_polygon", "viability.certify.sampled"),
    ("viability.certify", "constraint_intervals", "viability.certify.intervals"),
    ("viability.certify", "polygon_interval", "viability.certify.intervals"),
    ("viability.certify", "position_interval", "viability.certify.intervals"),
    ("viability.certify", "velocity_interval", "viability.certify.intervals"),
    ("viability.certify", "contained_in_maximal", "viability.certify.maximal"),
    ("viability.certify", "greedy_peak", "viability.certify.maximal"),
    ("viability.certify", "maximal_interval", "viability.certify.maximal"),
    ("viability.certify", "sampled_peak", "viability.certify.maximal"),
    ("viability.certify", "upper_position_bound", "viability.certify.kernels"),
    ("viability.certify", "worst_margin", "viability.certify.certificate"),
    ("viability.certify.intervals", "maximal_interval", "viability.certify.maximal"),
    ("viability.certify.intervals", "sampled_peak", "viability.certify.maximal"),
    ("viability.certify.intervals", "upper_position_bound", "viability.certify.kernels"),
    ("viability.certify.intervals", "offset_vertices", "viability.certify.kernels"),
    ("viability.certify.certificate", "contained_in_maximal", "viability.certify.maximal"),
    ("viability.certify.certificate", "greedy_peak", "viability.certify.maximal"),
    ("viability.sets", "box_halfplanes", "viability.sets.linear"),
    ("viability.sets", "halfplane_margin", "viability.sets.robot"),
    ("viability.sets", "optimal_chains", "viability.sets.chain"),
    ("viability.sets", "polygon_arrays", "viability.sets.polygon"),
    ("viability.sets", "shoelace_area", "viability.sets.geometry"),
    ("viability.sets", "unit_shape", "viability.sets.chain"),
    ("viability.mpc", "PLAN_TOL", "viability.mpc.controller"),
    ("viability.mpc", "stop_braking", "viability.mpc.controller"),
    ("viability.mpc", "POLYGON_KINDS", "viability.mpc.config"),
    ("viability.mpc", "POSITION_MODES", "viability.mpc.config"),
    ("viability.mpc", "Screened", "viability.mpc.backend"),
    ("viability.mpc", "build_qp", "viability.mpc.build"),
    ("viability.mpc", "horizon_maps", "viability.mpc.build"),
    ("viability.mpc", "joint_sets", "viability.mpc.build"),
    ("viability.io", "BandCertificate", "viability.certify"),
    ("viability.io", "certify_band", "viability.certify"),
    ("viability.io", "VelocityBand", "viability.sets"),
    ("viability.io", "DescriptionError", "viability.errors"),
    ("viability.io", "build_constraints", "viability.io.robot"),
    ("viability.io", "parse_defaults", "viability.io.describe"),
]


@pytest.mark.parametrize(("old", "name", "home"), MOVED)
def test_an_old_path_warns_naming_the_home_and_returns_the_same_object(old: str, name: str,
                                                                        home: str) -> None:
    message = rf"^{old}\.{name} is deprecated; use {home}\.{name} "
    with pytest.warns(DeprecationWarning, match=message):
        obj = getattr(importlib.import_module(old), name)
    assert obj is getattr(importlib.import_module(home), name)


def test_an_old_from_import_warns_too() -> None:
    with pytest.warns(DeprecationWarning, match=r"viability\.sets\.MaximalSet"):
        from viability import MaximalSet  # type: ignore[attr-defined]
    from viability.sets import MaximalSet as home

    assert MaximalSet is home


def test_an_unknown_name_is_still_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match=r"module 'viability' has no attribute 'nope'"):
        viability.nope  # type: ignore[attr-defined]  # noqa: B018
    with pytest.raises(ImportError):
        from viability.certify import nope  # type: ignore[attr-defined]  # noqa: F401


def _public(module: types.ModuleType) -> set[str]:
    return {n for n in dir(module) if not n.startswith("_")
            and not isinstance(getattr(module, n), types.ModuleType)}


def test_the_top_level_is_the_tour_and_nothing_else() -> None:
    assert len(viability.__all__) <= 14
    assert _public(viability) == set(viability.__all__)
    assert {"JointLimits", "RobotLimits", "optimal_polygon", "sampled_polygon",
            "certify_polygon", "safe_input", "StepBounds", "quarter_area_ratio",
            "ViabilityError", "JointSpaceMPC", "MPCConfig",
            "robot_constraints"} == set(viability.__all__)


def test_import_viability_loads_neither_the_mpc_nor_the_robot_readers() -> None:
    code = ("import sys, viability\n"
            "assert 'viability.mpc' not in sys.modules and 'viability.io' not in sys.modules\n"
            "from viability.mpc import MPCConfig\n"
            "assert viability.MPCConfig is MPCConfig\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("name", ["viability", *MODULES])
def test_every_exported_name_resolves_silently_and_none_is_private(name: str) -> None:
    mod = importlib.import_module(name)
    exported = getattr(mod, "__all__", [])
    assert not [n for n in exported if n.startswith("_")]
    if (mod.__doc__ or "").startswith("Deprecated alias"):
        return  # every name of a deprecated module warns by design (test_jerk_deprecated.py)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        for attr in exported:
            getattr(mod, attr)


def test_the_repository_uses_no_old_path() -> None:
    code = ("import importlib, pkgutil, warnings, viability\n"
            "warnings.filterwarnings('error', message='.*is deprecated; use viability',"
            " category=DeprecationWarning)\n"
            "for m in pkgutil.walk_packages(viability.__path__, 'viability.'):\n"
            "    importlib.import_module(m.name)\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]


def test_certify_tolerance_is_the_module_and_its_function_stays_reachable() -> None:
    import viability.certify
    import viability.certify.tolerance as module
    from viability.certify import joint_tolerance
    from viability.limits import JointLimits

    assert isinstance(module, types.ModuleType)
    assert viability.certify.tolerance is module is sys.modules["viability.certify.tolerance"]
    assert module.tolerance is joint_tolerance
    lim = JointLimits.symmetric(3.0, 2.0, 3.0)
    with pytest.warns(DeprecationWarning, match=r"viability\.certify\.joint_tolerance"):
        old = module(lim, 0.008)  # type: ignore[operator]
    assert old == joint_tolerance(lim, 0.008) == module.tolerance(lim, 0.008)


# ---------------------------------------------------------------------------------------------
# The backend registry.


@pytest.fixture
def registry() -> Iterator[dict[str, Any]]:
    from viability.mpc import backend

    saved = dict(backend._REGISTRY)
    yield backend._REGISTRY
    backend._REGISTRY.clear()
    backend._REGISTRY.update(saved)


class CountingDAQP:
    """A user's backend: DAQP, counting its solves; it can report active constraints."""

    name = "counting"
    solves = 0

    def __init__(self, qp: Any, settings: Mapping[str, Any]) -> None:
        from viability.mpc.daqp_ import DAQPBackend

        self.inner = DAQPBackend(qp, settings)
        self.report_active = False

    def reset(self, joints: Any = None) -> None:
        self.inner.reset(joints)

    def solve(self, joints: Any, vec: Any) -> Any:
        type(self).solves += 1
        self.inner.report_active = self.report_active
        return self.inner.solve(joints, vec)


@pytest.mark.parametrize("screen", [False, True])
def test_a_user_registered_backend_runs_the_mpc(registry: dict[str, Any], screen: bool) -> None:
    from viability.mpc import (
        JointSpaceMPC,
        MPCConfig,
        ReportsActive,
        load_backend,
        register_backend,
        registered_backends,
    )
    from viability.paper import ur10_limits

    register_backend("user_counting", CountingDAQP)
    assert "user_counting" in registered_backends()
    assert load_backend("user_counting") is CountingDAQP
    CountingDAQP.solves = 0
    mpc = JointSpaceMPC(ur10_limits(), MPCConfig(sides=4, solver="user_counting",
                                                 screen=screen))
    inner = mpc.backend.inner if screen else mpc.backend  # type: ignore[attr-defined]
    assert isinstance(inner, CountingDAQP) and isinstance(inner, ReportsActive)
    assert inner.report_active is screen  # Screened asks through the protocol
    x = np.zeros(12)  # every joint asked 0.5 rad past q_max: the QPs are constrained
    res = mpc.step(x, np.full((20, 6), 3.5))
    assert res.status == "solved" and CountingDAQP.solves >= 1


def test_a_backend_can_be_registered_by_module_path(registry: dict[str, Any]) -> None:
    from viability.mpc import load_backend, register_backend
    from viability.mpc.osqp_ import OSQPBackend

    register_backend("user_osqp", "viability.mpc.osqp_:OSQPBackend")
    assert load_backend("user_osqp") is OSQPBackend
    register_backend("user_missing", "no_such_package_xyz.backend:Thing")
    with pytest.raises(SolverError, match=r"^solver 'user_missing' needs the "
                                          r"no_such_package_xyz package$"):
        load_backend("user_missing")


def test_shipped_backends_are_registered_by_name() -> None:
    from viability.mpc import load_backend
    from viability.mpc.daqp_ import DAQPBackend
    from viability.mpc.osqp_ import OSQPBackend

    assert load_backend("daqp") is DAQPBackend and load_backend("osqp") is OSQPBackend


@pytest.mark.parametrize(("name", "factory", "message"), [
    ("not a name", CountingDAQP, r"^name must be a backend name"),
    ("ok", 3, r"^factory must be a callable \(qp, settings\) -> backend or a 'module:attribute'"),
    ("ok", "no_colon", r"^factory must be a callable"),
])
def test_a_bad_registration_is_refused(registry: dict[str, Any], name: str, factory: Any,
                                       message: str) -> None:
    from viability.mpc import register_backend

    with pytest.raises(SetError, match=message):
        register_backend(name, factory)
    assert "ok" not in registry
