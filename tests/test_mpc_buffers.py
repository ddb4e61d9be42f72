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
    tab = address_table(spec)
    assert tab.shape == (7, 4) and tab[2].tolist()[1:] == [2, 2, 2]
    assert _touch(tab) == 5.0
    assert arrays[0][2] == 1.5 and arrays[1][1, 2] == 2.5 and arrays[3][0] == 7
    assert arrays[4][1, 0] == 8 and arrays[5][0, 1] == 9 and arrays[6][1, 1]


@pytest.mark.parametrize(("array", "dtype", "ndim", "why"), [
    (np.zeros(4, np.float32), np.float64, 1, "float32"),
    (np.zeros((2, 2)), np.float64, 1, r"\(2, 2\)"),
    (np.zeros((4, 4))[:, ::2], np.float64, 2, "C-contiguous: False"),
    (np.zeros((3, 3)).T[:2], np.float64, 2, "C-contiguous: False"),
])
def test_a_buffer_the_kernel_would_misread_is_refused_by_name(
        array: np.ndarray, dtype: type, ndim: int, why: str) -> None:
    with pytest.raises(ValueError, match=f"buffer out .*{why}"):
        address_table([("out", array, dtype, ndim)])
