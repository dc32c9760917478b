"""Limited-memory BFGS with a force stopping rule, written for the relaxation loop.

Why not NLopt's LD_LBFGS (still selectable): at the paper's tissue size NLopt's own
bookkeeping costs more per evaluation than our energy kernel, it cannot stop on the force
criterion without an exception from inside the callback. Here the two-loop recursion (with the
step's slope and largest entry), the trial point, the finiteness check and the curvature-pair
update are compiled passes (numba), one call each per iteration, and the line search is
backtracking from the unit quasi-Newton step (which L-BFGS almost always accepts). Every sum
runs in index order, as the separate passes did, so the fused ones give the same bits
(replayed L = 10 relaxations: identical states, 11-12 % less wall time plain, 6 %
preconditioned). Tried and not kept, both measured on the default scene at L = 10: seeding
each relaxation with the previous step's curvature pairs (no evaluations saved) and a
graph-Laplacian initial Hessian (5 % fewer evaluations). The ``precondition``
argument of :func:`minimize` takes the initial inverse Hessian; :mod:`simulator.relax` passes
the sparse finite-difference Hessian there on hard relaxations (``relax.precondition``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

C1 = 1e-4           # Armijo constant
# Near the minimum the energy differences reach round-off: then a step is also accepted by the
# approximate Wolfe conditions of Hager & Zhang (2005), which read the slope at the new point
# (exact to far smaller differences) and allow f to rise by round-off, APPROX_SLACK |f|.
APPROX_SLACK = 1e-8
MAX_BACKTRACKS = 40


@njit(cache=True)
def dot(a, b):
    """Plain-loop dot product. NumPy's goes through BLAS, whose threads cost ~1 ms per call on
    vectors of 10^4-10^5 entries on a loaded 2-core machine (27x the arithmetic) and whose
    partial sums depend on the machine's core count."""
    s = 0.0
    for i in range(a.size):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def _first_loop(g, S, Y, rho, head, count):
    """q = g through the newest-first half of the two-loop recursion; alpha per pair."""
    size = S.shape[0]
    n = g.size
    q = g.copy()
    alpha = np.empty(count)
    for j in range(count - 1, -1, -1):
        i = (head - count + j) % size
        a = rho[i] * dot(S[i], q)
        alpha[j] = a
        for k in range(n):
            q[k] -= a * Y[i, k]
    return q, alpha


@njit(cache=True)
def _second_loop(r, alpha, S, Y, rho, head, count, g):
    """The oldest-first half, in place on ``r = H0 q``; returns ``d = -r``, ``d . g`` and
    ``max |d|``."""
    size = S.shape[0]
    n = r.size
    for j in range(count):
        i = (head - count + j) % size
        b = rho[i] * dot(Y[i], r)
        c = alpha[j] - b
        for k in range(n):
            r[k] += c * S[i, k]
    return _negate(r, g)


@njit(cache=True)
def _negate(r, g):
    """``d = -r`` in place; returns ``d``, ``d . g`` and ``max |d|``."""
    dmax = 0.0
    for k in range(r.size):
        r[k] = -r[k]
        v = abs(r[k])
        if v > dmax:
            dmax = v
    return r, dot(r, g), dmax


@njit(cache=True)
def _scaled(q, rho_last, y):
    """``q / (rho y . y)``: H0 = s'y / y'y, the usual scaling."""
    den = rho_last * dot(y, y)
    r = np.empty_like(q)
    for k in range(q.size):
        r[k] = q[k] / den
    return r


@njit(cache=True)
def _plain_direction(g, S, Y, rho, head, count):
    q, alpha = _first_loop(g, S, Y, rho, head, count)
    last = (head - 1) % S.shape[0]
    return _second_loop(_scaled(q, rho[last], Y[last]), alpha, S, Y, rho, head, count, g)


@njit(cache=True)
def _trial(x, step, d):
    xn = np.empty_like(x)
    for k in range(x.size):
        xn[k] = x[k] + step * d[k]
    return xn


@njit(cache=True)
def _all_finite(v):
    for k in range(v.size):
        if not np.isfinite(v[k]):
            return False
    return True


@njit(cache=True)
def _push(S, Y, rho, head, xn, x, gn, g):
    """Store ``s = xn - x``, ``y = gn - g`` in slot ``head`` if ``s . y > 1e-12 y . y``
    (positive curvature, which keeps H positive definite); returns whether it did and
    ``max |gn|``."""
    n = x.size
    sy = 0.0
    yy = 0.0
    gmax = 0.0
    for k in range(n):
        s = xn[k] - x[k]
        y = gn[k] - g[k]
        sy += s * y
        yy += y * y
        a = abs(gn[k])
        if a > gmax:
            gmax = a
    if not sy > 1e-12 * yy:
        return False, gmax
    for k in range(n):
        S[head, k] = xn[k] - x[k]
        Y[head, k] = gn[k] - g[k]
    rho[head] = 1.0 / sy
    return True, gmax


@dataclass
class Memory:
    """Curvature pairs ``s = x_{k+1} - x_k``, ``y = g_{k+1} - g_k`` (a ring buffer)."""

    size: int
    n: int
    S: np.ndarray = field(init=False)
    Y: np.ndarray = field(init=False)
    rho: np.ndarray = field(init=False)
    count: int = 0
    head: int = 0

    def __post_init__(self):
        self.S = np.zeros((self.size, self.n))
        self.Y = np.zeros((self.size, self.n))
        self.rho = np.zeros(self.size)

    def push(self, s: np.ndarray, y: np.ndarray) -> bool:
        """Add the pair ``(s, y)``; False (and nothing stored) without positive curvature."""
        return self.push_step(s, np.zeros_like(s), y, np.zeros_like(y))[0]

    def push_step(self, xn, x, gn, g) -> tuple[bool, float]:
        """Add ``s = xn - x``, ``y = gn - g`` (one compiled pass); returns whether it was
        kept and ``max |gn|``."""
        if self.size == 0:
            return False, float(np.abs(gn).max()) if gn.size else 0.0
        kept, gmax = _push(self.S, self.Y, self.rho, self.head, xn, x, gn, g)
        if kept:
            self.head = (self.head + 1) % self.size
            self.count = min(self.count + 1, self.size)
        return kept, gmax

    def direction(self, g: np.ndarray, precondition=None) -> np.ndarray:
        """The quasi-Newton step ``-H g``; ``precondition(v)`` applies the initial ``H0``."""
        return self.step_direction(g, precondition)[0]

    def step_direction(self, g: np.ndarray, precondition=None) -> tuple[np.ndarray, float, float]:
        """``d = -H g``, the slope ``d . g`` and ``max |d|``."""
        if self.count == 0:
            # a copy of g (or of H0 g): _negate works in place
            return _negate(np.array(g if precondition is None else precondition(g), dtype=np.float64), g)
        if precondition is None:
            return _plain_direction(g, self.S, self.Y, self.rho, self.head, self.count)
        q, alpha = _first_loop(g, self.S, self.Y, self.rho, self.head, self.count)
        # H0 = the preconditioner itself, unscaled: it is a Hessian, and scaling it by
        # s'y / y'H0 y would cost a second solve per iteration (a solve costs ~2 evaluations)
        r = np.asarray(precondition(q), dtype=np.float64)   # a new array (SuperLU solve): updated in place
        return _second_loop(r, alpha, self.S, self.Y, self.rho, self.head, self.count, g)

    def clear(self) -> None:
        self.count = self.head = 0


@dataclass(frozen=True)
class Result:
    x: np.ndarray
    f: float
    gmax: float
    iterations: int
    evaluations: int
    status: str   # SUCCESS | MAXEVAL_REACHED | MAXTIME_REACHED | ROUNDOFF_LIMITED | NONFINITE


def minimize(fun, x0: np.ndarray, gtol: float, max_evaluations: int, max_seconds: float,
             memory: Memory, precondition=None) -> Result:
    """Minimise ``fun`` from ``x0`` until ``max |grad| < gtol``.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (f, g)``; ``f = inf`` with a finite ``g`` marks an inadmissible point
        (a barrier crossed), which the line search steps back from; a NaN stops the run.
    x0 : ndarray (n,)
    gtol : float
        Force tolerance on the largest gradient component.
    max_evaluations, max_seconds : caps on the work.
    memory : Memory
        Curvature pairs to start from (updated in place; pass a fresh one for a cold start).
    precondition : callable, optional
        ``precondition(v) -> H0 v``, the initial inverse Hessian, returning a new array (the
        two-loop recursion updates it in place); default the scaled identity.

    Returns
    -------
    Result
        The last accepted point (the lowest energy seen), its gradient's largest component and
        the stopping status. ``ROUNDOFF_LIMITED``: no step lowers ``f`` even along ``-g``.
    """
    t0 = time.perf_counter()
    x = np.array(x0, dtype=float)
    f, g = fun(x)
    nfev, nit = 1, 0
    if not np.isfinite(f) or not np.all(np.isfinite(g)):
        return Result(x, f, np.inf, 0, nfev, "NONFINITE")
    gmax = float(np.abs(g).max()) if g.size else 0.0
    fresh = False
    while True:
        if gmax < gtol:
            return Result(x, f, gmax, nit, nfev, "SUCCESS")
        if nfev >= max_evaluations:
            return Result(x, f, gmax, nit, nfev, "MAXEVAL_REACHED")
        if time.perf_counter() - t0 > max_seconds:
            return Result(x, f, gmax, nit, nfev, "MAXTIME_REACHED")
        d, slope, dmax = memory.step_direction(g, precondition)
        if not slope < 0:
            memory.clear()
            d, slope, dmax = memory.step_direction(g, precondition)
        if memory.count == 0 and precondition is None:
            # steepest descent: a first step that moves no coordinate by more than 1e-3
            step = min(1.0, 1e-3 / max(dmax, 1e-300))
        else:
            step = 1.0
        slack = APPROX_SLACK * abs(f)
        accepted = False
        for _ in range(MAX_BACKTRACKS):
            xn = _trial(x, step, d)
            fn, gn = fun(xn)
            nfev += 1
            if np.isnan(fn) or not _all_finite(gn):
                return Result(x, f, gmax, nit, nfev, "NONFINITE")
            if fn <= f + C1 * step * slope or (
                    fn <= f + slack and -0.9 * -slope <= dot(gn, d) <= (1 - 2 * C1) * -slope):
                accepted = True
                break
            step *= 0.5 if fn == np.inf else max(0.1, min(0.5, -0.5 * slope * step / (fn - f - slope * step)))
            if nfev >= max_evaluations:
                break
        if not accepted:
            if fresh or memory.count == 0:
                return Result(x, f, gmax, nit, nfev, "ROUNDOFF_LIMITED" if nfev < max_evaluations
                              else "MAXEVAL_REACHED")
            memory.clear()   # the quasi-Newton model misled the search: forget it once
            fresh = True
            continue
        fresh = False
        gmax = memory.push_step(xn, x, gn, g)[1]
        x, f, g = xn, fn, gn
        nit += 1
