"""The compiled steps' one argument (viability.mpc.buffers): a table of addresses and shapes."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from numba import njit

from viability.mpc.buffers import address_table, b2, f1, f2, f3, i1, i2, w2


@njit
def _touch(tab: np.ndarray) -> float:
    """Write through every helper's view; return what f3 reads."""
    f1(tab, 0)[2] = 1.5
    f2(tab, 1)[1, 2] = 2.5
    i1(tab, 3)[0] = 7
    i2(tab, 4)[1, 0] = 8
    w2(tab, 5)[0, 1] = 9
    b2(tab, 6)[1, 1] = True
    return float(f3(tab, 2)[1, 0, 1])


def test_the_kernels_views_are_the_buffers_themselves() -> None:
    arrays = [np.zeros(4), np.zeros((2, 3)), np.arange(8.0).reshape(2, 2, 2),
              np.zeros(2, np.int64), np.zeros((2, 2), np.int64), np.zeros((2, 3), np.int32),
              np.zeros((2, 2), np.bool_)]
    spec = [(f"a{k}", a, a.dtype, a.ndim) for k, a in enumerate(arrays)]
    tab = address_table(spec, stamp=12345)
    assert tab.shape == (8, 4) and tab[2].tolist()[1:] == [2, 2, 2]
    assert tab[-1].tolist() == [12345, 0, 0, 0]
    assert _touch(tab) == 5.0
    assert arrays[0][2] == 1.5 and arrays[1][1, 2] == 2.5 and arrays[3][0] == 7
    assert arrays[4][1, 0] == 8 and arrays[5][0, 1] == 9 and arrays[6][1, 1]


@pytest.mark.parametrize(("array", "dtype", "ndim", "why"), [
    (np.zeros(4, np.float32), np.float64, 1, "float32"),
    (np.zeros((2, 2)), np.float64, 1, r"\(2, 2\)"),
    (np.zeros((4, 4))[:, ::2], np.float64, 2, "C-contiguous: False"),
    (np.zeros((3, 3)).T[:2], np.float64, 2, "C-contiguous: False"),
    (np.frombuffer(bytearray(8 * 4 + 1), np.float64, 4, 1), np.float64, 1, "aligned: False"),
])
def test_a_buffer_the_kernel_would_misread_is_refused_by_name(
        array: np.ndarray, dtype: type, ndim: int, why: str) -> None:
    with pytest.raises(ValueError, match=f"buffer out .*{why}"):
        address_table([("out", array, dtype, ndim)], stamp=0)


@njit
def _rows(tab: np.ndarray) -> np.ndarray:
    """Every row's address as the kernel's own helpers see it (f3 of a 1-D row: its start)."""
    return np.array([tab[k, 0] for k in range(tab.shape[0] - 1)])


def _cores() -> list[tuple[str, object, tuple[tuple[str, type, int], ...]]]:
    pytest.importorskip("daqp")
    from viability.jerk import JerkLimits
    from viability.mpc import JerkMPC, JerkMPCConfig, JointSpaceMPC, MPCConfig, daqp_c
    from viability.mpc.core import OWN
    from viability.mpc.jerk_core import OWN as JERK_OWN
    from viability.mpc.kernel import TABLE
    from viability.paper import ur10_limits

    if isinstance(daqp_c.load(), str):  # pragma: no cover - the core's own installation
        pytest.skip(f"the compiled core cannot run here: {daqp_c.load()}")
    lim = JerkLimits(q_min=-0.3, q_max=0.5, v_min=-1.5, v_max=2.0, a_min=-4.0, a_max=6.0,
                     j_min=-60.0, j_max=40.0)
    out = [("acceleration", JointSpaceMPC(ur10_limits(), MPCConfig(core="compiled"))._core,
            TABLE + OWN)]
    for mode in ("box", "polytope"):
        jm = JerkMPC([lim, lim], JerkMPCConfig(core="compiled", period=0.01, horizon=8,
                                               mode=mode))
        out.append((f"jerk {mode}", jm._core, TABLE + JERK_OWN))
    return out


def test_every_core_table_names_its_own_buffers_in_the_bodys_order() -> None:
    """Row k of a core's table is the buffer its step body takes k-th (same-kind swaps such as
    vb/vn or meta/clock, which typing cannot catch, included), and the stamp is the last row."""
    for what, core, spec in _cores():
        tab = core.table  # type: ignore[attr-defined]
        assert tab.shape == (len(spec) + 1, 4), what
        for k, (name, _, ndim) in enumerate(spec):
            a = getattr(core, name)
            assert tab[k, 0] == a.ctypes.data, (what, name)
            assert tab[k, 1:1 + ndim].tolist() == list(a.shape), (what, name)
        assert np.array_equal(_rows(tab), tab[:-1, 0]), what


def test_a_kernel_refuses_a_table_of_other_sources_and_is_recompiled_once(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A stamp that is not the kernel's: nothing is touched, the kernel is compiled afresh,
    and where the table still does not match it is an error, never a step on foreign memory."""
    from viability.errors import SolverError
    from viability.mpc import core as acc

    _, cc, _ = _cores()[0]
    before = cc.out.copy(), cc.meta.copy()  # type: ignore[attr-defined]
    x = np.zeros(12)
    ref = np.zeros((cc.horizon, 6))  # type: ignore[attr-defined]
    bad = cc.table.copy()  # type: ignore[attr-defined]
    bad[-1, 0] += 1
    assert acc.step_kernel(x, ref, bad) is False
    assert np.array_equal(cc.out, before[0]) and np.array_equal(cc.meta, before[1])  # type: ignore[attr-defined]
    calls: list[int] = []
    monkeypatch.setattr(acc.step_kernel, "recompile", lambda: calls.append(1))
    monkeypatch.setattr(cc, "table", bad)
    with pytest.raises(SolverError, match="refuses its buffers' table"):
        cc.load_kernel(acc.step_kernel, x, ref)  # type: ignore[attr-defined]
    assert calls == [1]
