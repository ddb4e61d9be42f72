"""An exact oracle for the one-step guarantee over the whole supported numeric range.

Shared by ``tests/test_certify_range.py`` (a fast slice) and ``benchmarks/range_sweep.py`` (the
sweep). Every judgement is made in rational arithmetic (:class:`fractions.Fraction`) on the
floats the library returns: the next state ``x⁺`` of the sampled joint, the peak
``q - q̇²/(2u)`` of the position when it falls inside the period, the limits, and the rows of
the certified set ``A x ≤ b + 2h`` (the polygon's own ``A``, ``b`` and the allowance ``h`` of
:mod:`viability.certify.tolerance`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from viability.certify import admissible_interval, joint_tolerance, safe_input, sampled_polygon
from viability.errors import SetError
from viability.limits import SUPPORTED, JointLimits

F = Fraction


def draw_limits(rng: np.random.Generator) -> JointLimits:
    """Random limits over the whole supported range: log-uniform magnitudes, large offsets.

    Ranges, speeds and accelerations are log-uniform in ``[1e-9, 1e9]`` (asymmetric by up to
    100×), offsets ``0`` or log-uniform up to ``1e9``, redrawn until the range spans the
    ``2^20`` units in the last place the supported range asks for.
    """
    lo, hi = math.log10(SUPPORTED["min_magnitude"]), math.log10(SUPPORTED["max_magnitude"])
    while True:
        L = 10 ** rng.uniform(lo, hi)
        off = 0.0 if rng.random() < 0.2 else float(rng.choice([-1, 1])) * 10 ** rng.uniform(-3, 9)
        q_min = off - L * rng.uniform(0.0, 1.0)
        q_max = q_min + L
        if max(abs(q_min), abs(q_max)) > SUPPORTED["max_position"] or not q_min < q_max:
            continue
        span = q_max - q_min
        if not (SUPPORTED["min_magnitude"] <= span <= SUPPORTED["max_magnitude"]) or (
                span < SUPPORTED["min_range_ulps"] * math.ulp(max(abs(q_min), abs(q_max)))):
            continue

        def mag(base: float) -> float:
            return float(np.clip(base, 10 ** lo, 10 ** hi))

        v = 10 ** rng.uniform(lo, hi)
        a = 10 ** rng.uniform(lo, hi)
        return JointLimits(q_min=q_min, q_max=q_max, v_min=-mag(v * 10 ** rng.uniform(-2, 2)),
                           v_max=mag(v), a_min=-mag(a * 10 ** rng.uniform(-2, 2)),
                           a_max=mag(a))


def draw_period(rng: np.random.Generator) -> float:
    """A period log-uniform in the supported ``[1e-6, 10]`` s."""
    return float(10 ** rng.uniform(-6.0, 1.0))


@dataclass
class Judge:
    """Exact checks for one polygon, joint, period and scheme."""

    A: np.ndarray
    b: np.ndarray
    lim: JointLimits
    T: float
    scheme: str
    relax: float = 2.0
    _Af: list[tuple[Fraction, Fraction]] = field(default_factory=list)
    _bf: list[Fraction] = field(default_factory=list)

    def __post_init__(self) -> None:
        h = joint_tolerance(self.lim, self.T).rows(self.A)
        self.beta = self.b + self.relax * h  # float prefilter only
        self._Af = [(F(float(r[0])), F(float(r[1]))) for r in self.A]
        self._bf = [F(float(bi)) + F(self.relax) * F(float(hi)) for bi, hi in zip(self.b, h,
                                                                                  strict=True)]
        self._scale = np.abs(self.A) @ np.array([1.0, 1.0])
        self.T_ = F(self.T)

    def in_set(self, q: Fraction, v: Fraction) -> bool:
        """``A x ≤ b + relax·h`` exactly (rows far inside skipped by a safe float test)."""
        qf, vf = float(q), float(v)
        if not (math.isfinite(qf) and math.isfinite(vf)):
            return False
        res = self.A @ np.array([qf, vf]) - self.beta
        bound = 1e-9 * (np.abs(self.A) @ np.array([abs(qf), abs(vf)]) + np.abs(self.beta)) \
            + 1e-300
        for i in np.flatnonzero(res > -bound).tolist():
            aq, av = self._Af[i]
            if aq * q + av * v > self._bf[i]:
                return False
        return True

    def step(self, q: float, v: float, u: float) -> tuple[Fraction, Fraction]:
        """The exact next state from the float state and input."""
        T, U = self.T_, F(u)
        g = T * T / 2 if self.scheme == "acceleration" else T * T
        return F(q) + T * F(v) + g * U, F(v) + T * U

    def limits_ok(self, q: float, v: float, u: float, nxt: tuple[Fraction, Fraction]) -> bool:
        """Input, next velocity and the position over the period within the true limits."""
        lim = self.lim
        qn, vn = nxt
        if not (F(lim.a_min) <= F(u) <= F(lim.a_max)):
            return False
        if not (F(lim.v_min) <= vn <= F(lim.v_max)):
            return False
        if not (F(lim.q_min) <= qn <= F(lim.q_max)):
            return False
        if self.scheme == "acceleration" and u != 0.0:
            Q, V, U = F(q), F(v), F(u)
            t = -V / U
            if 0 < t < self.T_:
                peak = Q - V * V / (2 * U)
                if not (F(lim.q_min) <= peak <= F(lim.q_max)):
                    return False
        return True

    def good(self, q: float, v: float, u: float) -> bool:
        """Whether ``u`` from ``(q, v)`` lands in the set and keeps within the limits."""
        if not math.isfinite(u):
            return False
        nxt = self.step(q, v, u)
        return self.in_set(*nxt) and self.limits_ok(q, v, u, nxt)


def boundary_states(judge: Judge, rng: np.random.Generator, n_edge: int = 1,
                    ) -> list[tuple[float, float]]:
    """Floats exactly inside ``A x ≤ b + 2h``: its vertices and points on its edges.

    The vertices are solved exactly (consecutive rows), rounded, and pulled towards the
    centroid by the smallest of a few fractions that puts them exactly inside.
    """
    m = len(judge._bf)
    verts = []
    for k in range(m):
        (a1, b1), (a2, b2) = judge._Af[k - 1], judge._Af[k]
        c1, c2 = judge._bf[k - 1], judge._bf[k]
        det = a1 * b2 - b1 * a2
        if det == 0:
            continue
        verts.append(((c1 * b2 - b1 * c2) / det, (a1 * c2 - c1 * a2) / det))
    if not verts:
        return []
    cq = sum(p[0] for p in verts) / len(verts)
    cv = sum(p[1] for p in verts) / len(verts)
    pts = list(verts)
    for k in range(len(verts)):
        for _ in range(n_edge):
            t = F(float(rng.uniform()))
            p, r = verts[k - 1], verts[k]
            pts.append((p[0] + t * (r[0] - p[0]), p[1] + t * (r[1] - p[1])))
    out = []
    for pq, pv in pts:
        for s in (F(0), F(1, 10**12), F(1, 10**9), F(1, 10**6), F(1, 10**3)):
            q, v = float(pq + s * (cq - pq)), float(pv + s * (cv - pv))
            if judge.in_set(F(q), F(v)):
                out.append((q, v))
                break
    return out


@dataclass
class Counts:
    """What a sweep counts (each a number of events)."""

    cases: int = 0
    built: int = 0
    refused: int = 0
    refused_slow: int = 0  # refusals that took more than 1 s of CPU
    other_errors: int = 0
    states: int = 0
    empty: int = 0
    bad_ends: int = 0
    loop_steps: int = 0
    bad_steps: int = 0
    build_cpu: list[float] = field(default_factory=list)
    refuse_cpu: list[float] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)

    def merge(self, other: Counts) -> None:
        for k, v in vars(other).items():
            if isinstance(v, list):
                getattr(self, k).extend(v)
            else:
                setattr(self, k, getattr(self, k) + v)

    def summary(self) -> dict[str, Any]:
        out = {k: v for k, v in vars(self).items() if not isinstance(v, list)}
        for k in ("build_cpu", "refuse_cpu"):
            vals = getattr(self, k)
            out[k + "_median"] = float(np.median(vals)) if vals else None
            out[k + "_max"] = float(np.max(vals)) if vals else None
        return out


def check_case(lim: JointLimits, h: int, T: float, scheme: str, rng: np.random.Generator, *,
               loops: int = 2, steps: int = 200, max_states: int = 60) -> Counts:
    """Build, probe the boundary states' intervals and run closed loops; count failures."""
    c = Counts(cases=1)
    t0 = time.process_time()
    try:
        poly = sampled_polygon(lim, h, T, integration=scheme)
    except SetError as e:
        dt = time.process_time() - t0
        c.refused, c.refused_slow = 1, int(dt > 1.0)
        c.refuse_cpu.append(dt)
        c.messages.append(str(e)[:160])
        return c
    except Exception as e:
        c.other_errors = 1
        c.messages.append(f"{type(e).__name__}: {str(e)[:160]}")
        return c
    c.built = 1
    c.build_cpu.append(time.process_time() - t0)
    judge = Judge(np.asarray(poly.A), np.asarray(poly.b), lim, T, scheme)
    states = boundary_states(judge, rng)
    if len(states) > max_states:
        idx = rng.choice(len(states), max_states, replace=False)
        states = [states[i] for i in sorted(idx)]
    if not states:
        return c
    xs = np.array(states)
    lo, hi = admissible_interval(poly, lim, xs, T, integration=scheme)
    for (q, v), a, bb in zip(states, lo.tolist(), hi.tolist(), strict=True):
        c.states += 1
        if not a <= bb:
            c.empty += 1
            continue
        for u in (a, bb, 0.5 * (a + bb)):
            if not judge.good(q, v, u):
                c.bad_ends += 1
    span = lim.a_max - lim.a_min
    for _ in range(loops):
        q, v = states[int(rng.integers(len(states)))]
        for _ in range(steps):
            r = rng.random()
            wish = (lim.a_min - span if r < 0.25 else lim.a_max + span if r < 0.5
                    else float(rng.uniform(lim.a_min, lim.a_max)))
            u = float(safe_input(poly, lim, [q, v], T, wish, integration=scheme))
            c.loop_steps += 1
            nxt = judge.step(q, v, u)
            ok = judge.in_set(*nxt) and judge.limits_ok(q, v, u, nxt)
            q, v = float(nxt[0]), float(nxt[1])
            if not ok or not judge.in_set(F(q), F(v)):
                c.bad_steps += 1
    return c
