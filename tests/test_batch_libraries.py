"""BatchStepBounds on PyTorch and JAX tensors: the same results as on numpy, on the device.

PyTorch (eager) gives numpy's results bit for bit: 1,000 random states per robot of
:mod:`tests.batch_cases` (4,000 in all) for the boxes and ``inside``, 100 per robot for the
braking law and the projections; ``torch.compile`` compiles the box (a tiny case: inductor
takes seconds). JAX eager and under ``jax.jit`` agree with numpy to a few units in the last
place, not bit for bit: XLA's CPU compiler turns a division by a scalar into a multiplication
by its reciprocal and fuses multiply-adds (the tests bound the difference, and check that
every action returned lies in the box JAX computes).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.batch_cases import CASES, draw_states, robots, same_bits
from viability.certify import sampled_polygon
from viability.certify.batch import BatchStepBounds
from viability.paper import ur10_limits

STATES, SLOW = 1000, 100


def _numpy_results(bb: BatchStepBounds, X: np.ndarray, U: np.ndarray) -> dict[str, object]:
    out = {"box": bb.acceleration_box(X), "vbox": bb.velocity_box(X), "inside": bb.inside(X)}
    out["braking"] = bb.braking(X[:SLOW])
    out["project"] = bb.project_acceleration(X[:SLOW], U[:SLOW])
    return out


def _draw(k: int) -> tuple[BatchStepBounds, np.ndarray, np.ndarray]:
    robot = robots()[k]
    rng = np.random.default_rng(500 + k)
    X = draw_states(rng, robot, STATES)
    lim = robot.limits
    U = rng.uniform(-1.5, 1.5, size=(STATES, 3)) * (lim.a_max - lim.a_min)
    return BatchStepBounds.from_bounds(robot.bounds), X, U


def _flat(res: dict[str, object]) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for v in res.values():
        out += [np.asarray(a) for a in (v if isinstance(v, tuple) else (v,))]
    return out


@pytest.mark.parametrize("k", range(len(CASES)))
def test_torch_gives_numpy_results_bit_for_bit(k: int) -> None:
    torch = pytest.importorskip("torch")
    bb, X, U = _draw(k)
    want = _numpy_results(bb, X, U)
    got = _numpy_results(bb, torch.asarray(X), torch.asarray(U))
    lo, _ = got["box"]  # type: ignore[misc]
    assert isinstance(lo, torch.Tensor) and lo.dtype == torch.float64
    assert lo.device == torch.asarray(X).device
    for a, b in zip(_flat(want), [t.numpy() for t in _flat_torch(got)], strict=True):
        assert same_bits(a, b)
    assert bool((~got["project"][2]).any()) and bool(got["project"][2].any())  # type: ignore[index]


def _flat_torch(res: dict[str, object]) -> list:
    out: list = []
    for v in res.values():
        out += list(v) if isinstance(v, tuple) else [v]
    return out


def test_torch_float32_states_are_computed_in_float64() -> None:
    torch = pytest.importorskip("torch")
    lim, T = ur10_limits(), 0.008
    bb = BatchStepBounds([sampled_polygon(j, 4, T) for j in lim], lim, T)
    x = torch.zeros((5, 12), dtype=torch.float32)
    lo, _ = bb.acceleration_box(x)
    assert lo.dtype == torch.float64 and lo.shape == (5, 6)
    assert same_bits(lo.numpy(), bb.acceleration_box(np.zeros((5, 12)))[0])


def test_torch_compile_compiles_the_box() -> None:
    torch = pytest.importorskip("torch")
    lim, T = ur10_limits(), 0.008
    bb = BatchStepBounds([sampled_polygon(j, 4, T) for j in lim], lim, T)
    rng = np.random.default_rng(0)
    X = np.c_[rng.uniform(lim.q_min, lim.q_max, (16, 6)), rng.uniform(lim.v_min, lim.v_max,
                                                                      (16, 6))]
    torch._dynamo.reset()
    box = torch.compile(bb.acceleration_box)
    lo, hi = box(torch.asarray(X))
    want = bb.acceleration_box(X)
    # inductor may fuse the row kernel: agreement to a few units in the last place
    np.testing.assert_allclose(lo.numpy(), want[0], rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(hi.numpy(), want[1], rtol=1e-14, atol=1e-300)


@pytest.fixture(scope="module")
def jnp():
    jax = pytest.importorskip("jax")
    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    return jnp


def _close(a: np.ndarray, b: np.ndarray, ulps: float) -> bool:
    """Equal where not finite, within ``ulps`` units in the last place elsewhere."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    fin = np.isfinite(a) & np.isfinite(b)
    if not (np.isnan(a) == np.isnan(b)).all():
        return False
    rest = ~fin & ~np.isnan(a)
    if not (a[rest] == b[rest]).all():
        return False
    scale = np.spacing(np.maximum(np.abs(a[fin]), np.abs(b[fin])))
    return bool((np.abs(a[fin] - b[fin]) <= ulps * scale).all())


@pytest.mark.parametrize("jit", [False, True])
def test_jax_agrees_with_numpy_to_a_few_units_in_the_last_place(jnp, jit: bool) -> None:
    import jax

    bb, X, U = _draw(1)
    X, U = X[:500], U[:500]

    def step(x, u):
        return (*bb.acceleration_box(x), bb.inside(x), *bb.project_acceleration(x, u))

    run = jax.jit(step) if jit else step
    lo, hi, ins, out, _, braked = run(jnp.asarray(X), jnp.asarray(U))
    assert lo.dtype == jnp.float64 and lo.shape == (500, 3)
    want_lo, want_hi = bb.acceleration_box(X)
    lim = bb.bounds[0].limits
    span = lim.a_max - lim.a_min
    if not jit:  # one operation at a time: only the divisions by T round differently
        assert _close(lo, want_lo, 4) and _close(hi, want_hi, 4)
    for a, w in ((lo, want_lo), (hi, want_hi)):  # fused: within 1e-14 of |u| + the span
        a = np.asarray(a)
        assert (np.isfinite(a) == np.isfinite(w)).all()
        fin = np.isfinite(w)
        assert (np.abs(a[fin] - w[fin]) <= 1e-14 * (np.abs(w) + span)[fin]).all()
    assert same_bits(np.asarray(ins), bb.inside(X))
    ok = np.asarray(~braked)
    assert ok.any() and (~ok).any()
    lo_, hi_ = np.asarray(lo), np.asarray(hi)
    out_ = np.asarray(out)
    assert (out_[ok] >= lo_[ok]).all() and (out_[ok] <= hi_[ok]).all()
    want = bb.project_acceleration(X, U)
    assert (np.abs(out_ - want[0])[ok] <= 1e-14 * (np.abs(want[0]) + span)[ok]).all()
    assert same_bits(np.asarray(braked), want[2]) or np.abs(want_lo - want_hi)[
        np.asarray(braked) != want[2]].max() <= 1e-12


def test_jax_braking_outside_the_set_stays_within_the_acceleration_limits(jnp) -> None:
    import jax

    bb, X, _ = _draw(3)
    X = X[:200]
    u = np.asarray(jax.jit(bb.braking)(jnp.asarray(X)))
    lim = bb.bounds[0].limits
    assert np.isfinite(u).all()
    assert (u >= lim.a_min).all() and (u <= lim.a_max).all()
    want = bb.braking(X)
    inside = bb.inside(X)
    span = lim.a_max - lim.a_min
    assert (np.abs(u - want)[inside] <= 1e-14 * (np.abs(want) + span)[inside]).all()
