"""Limited-memory BFGS with a force stopping rule, written for the relaxation loop.

Why not NLopt's LD_LBFGS (still selectable): at the paper's tissue size NLopt's own
bookkeeping costs more per evaluation than our energy kernel, it cannot stop on the force
criterion without an exception from inside the callback. Here the two-loop recursion is
compiled (numba) and the line search is backtracking from the unit quasi-Newton step (which
L-BFGS almost always accepts). Tried and not kept, both measured on the default scene at
L = 10: seeding each relaxation with the previous step's curvature pairs (no evaluations
saved) and a graph-Laplacian initial Hessian (5 % fewer evaluations). The ``precondition``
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
def _first_loop(g, S, Y, rho, order):
    q = g.copy()
    k = order.size
    alpha = np.empty(k)
    for j in range(k - 1, -1, -1):
        i = order[j]
        a = rho[i] * dot(S[i], q)
        alpha[j] = a
        q -= a * Y[i]
    return q, alpha


@njit(cache=True)
def _second_loop(r, alpha, S, Y, rho, order):
    for j in range(order.size):
        i = order[j]
        b = rho[i] * dot(Y[i], r)
        r += (alpha[j] - b) * S[i]
    return -r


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
        sy = dot(s, y)
        if not sy > 1e-12 * dot(y, y) or self.size == 0:
            return False   # no positive curvature along s: keep H positive definite
        self.S[self.head], self.Y[self.head], self.rho[self.head] = s, y, 1.0 / sy
        self.head = (self.head + 1) % self.size
        self.count = min(self.count + 1, self.size)
        return True

    def order(self) -> np.ndarray:
        """Slots oldest first."""
        return (np.arange(self.head - self.count, self.head) % max(self.size, 1)).astype(np.int64)

    def direction(self, g: np.ndarray, precondition=None) -> np.ndarray:
        """The quasi-Newton step ``-H g``; ``precondition(v)`` applies the initial ``H0``."""
        if self.count == 0:
            return -g if precondition is None else -precondition(g)
        order = self.order()
        q, alpha = _first_loop(g, self.S, self.Y, self.rho, order)
        last = (self.head - 1) % self.size
        y = self.Y[last]
        if precondition is None:
            r = q / (self.rho[last] * dot(y, y))
        else:
            # H0 = the preconditioner itself, unscaled: it is a Hessian, and scaling it by
            # s'y / y'H0 y would cost a second solve per iteration (a solve costs ~2 evaluations)
            r = precondition(q)
        return _second_loop(r, alpha, self.S, self.Y, self.rho, order)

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
        d = memory.direction(g, precondition)
        slope = dot(d, g)
        if not slope < 0:
            memory.clear()
            d = -g if precondition is None else -precondition(g)
            slope = dot(d, g)
        if memory.count == 0 and precondition is None:
            # steepest descent: a first step that moves no coordinate by more than 1e-3
            step = min(1.0, 1e-3 / max(float(np.abs(d).max()), 1e-300))
        else:
            step = 1.0
        slack = APPROX_SLACK * abs(f)
        accepted = False
        for _ in range(MAX_BACKTRACKS):
            xn = x + step * d
            fn, gn = fun(xn)
            nfev += 1
            if np.isnan(fn) or not np.all(np.isfinite(gn)):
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
        memory.push(xn - x, gn - g)
        x, f, g = xn, fn, gn
        gmax = float(np.abs(g).max())
        nit += 1
