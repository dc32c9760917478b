"""The fused numba kernel (simulator.energy.kernel) against the NumPy reference path."""
import itertools

import numpy as np
import pytest

from simulator import lattice
from simulator.division import divide
from simulator.energy import EnergyModel

OPTIONS = list(itertools.product(
    ["meyer", "barycentric"],  # mixed_area
    [0.0, 1e-3],               # gap_smoothing
    [0.0, 0.05],               # H0
    [0.0, 0.1],                # mu_b
    [0.0, 0.0125875],          # pressure
    [0.0, 0.5],                # lam
))


def _option_id(opt):
    return "{}-gs{}-H{}-mub{}-P{}-lam{}".format(*opt)


_CASES = {}


def perturbed_dome(L):
    """Dome with rings L, vertices perturbed (normal, scale 0.05), rest shapes off by 10 %."""
    if L not in _CASES:
        t, _ = lattice.build_dome(L, (-3, 4) if L >= 8 else (0, 0))
        rng = np.random.default_rng(L)
        X = t.vertices + rng.normal(scale=0.05, size=t.vertices.shape)
        _CASES[L] = (X, t.topology, t.rest_shape * [1.1, 0.9])
    return _CASES[L]


def divided_dome():
    """A dome where a random 40 % of the cells divided: cells with 4 to 8 sides."""
    if "divided" not in _CASES:
        t, _ = lattice.build_dome(6, (0, 0))
        rng = np.random.default_rng(1)
        sel = rng.random(t.n_cells) < 0.4
        t2, n = divide(t.with_(initial_area=np.where(sel, 0.4, 10.0) * t.initial_area), 2.0)
        assert n > 0
        X = t2.vertices + rng.normal(scale=0.05, size=t2.vertices.shape)
        _CASES["divided"] = (X, t2.topology, t2.rest_shape * [1.1, 0.9])
    return _CASES["divided"]


def model(opt, backend):
    mixed_area, gap_smoothing, H0, mu_b, pressure, lam = opt
    return EnergyModel(mu=1.0, lam=lam, mu_b=mu_b, pressure=pressure, H0=H0,
                       mixed_area=mixed_area, gap_smoothing=gap_smoothing, backend=backend)


def assert_same(a, b, grad=True):
    assert abs(a.total - b.total) <= 1e-12 * max(abs(b.total), 1.0)
    for name in ("elastic", "bending", "pressure", "volume"):
        va, vb = getattr(a, name), getattr(b, name)
        assert abs(va - vb) <= 1e-12 * max(abs(vb), 1.0), name
    assert a.cell_elastic.shape == b.cell_elastic.shape
    assert np.max(np.abs(a.cell_elastic - b.cell_elastic)) <= 1e-12
    if grad:
        assert a.grad.shape == b.grad.shape
        assert np.max(np.abs(a.grad - b.grad)) <= 1e-10
    else:
        assert a.grad is None and b.grad is None


@pytest.mark.parametrize("L", [4, 10])
@pytest.mark.parametrize("opt", OPTIONS, ids=_option_id)
def test_numba_matches_numpy(L, opt):
    X, topo, rest = perturbed_dome(L)
    a = model(opt, "numba").evaluate(X, topo, rest, grad=True)
    b = model(opt, "numpy").evaluate(X, topo, rest, grad=True)
    assert_same(a, b)


@pytest.mark.parametrize("opt", OPTIONS[::5], ids=_option_id)
def test_numba_matches_numpy_without_gradient(opt):
    X, topo, rest = perturbed_dome(10)
    a = model(opt, "numba").evaluate(X, topo, rest, grad=False)
    b = model(opt, "numpy").evaluate(X, topo, rest, grad=False)
    assert_same(a, b, grad=False)
    assert a.volume != 0.0


@pytest.mark.parametrize("opt", OPTIONS, ids=_option_id)
def test_numba_matches_numpy_divided(opt):
    X, topo, rest = divided_dome()
    assert topo.sides.min() == 4 and topo.sides.max() >= 8
    for grad in (True, False):
        a = model(opt, "numba").evaluate(X, topo, rest, grad=grad)
        b = model(opt, "numpy").evaluate(X, topo, rest, grad=grad)
        assert_same(a, b, grad=grad)


@pytest.mark.parametrize("opt", [
    ("meyer", 0.0, 0.0, 0.1, 0.0125875, 0.0),
    ("barycentric", 1e-3, 0.05, 0.1, 0.0125875, 0.5),
], ids=_option_id)
def test_numba_gradient_finite_differences(opt):
    X, topo, rest = perturbed_dome(4)
    m = model(opt, "numba")
    G = m.evaluate(X, topo, rest, grad=True).grad
    h = 1e-6
    fd = np.empty_like(X)
    for i in range(X.shape[0]):
        for k in range(3):
            Xp = X.copy()
            Xm = X.copy()
            Xp[i, k] += h
            Xm[i, k] -= h
            fd[i, k] = (m.evaluate(Xp, topo, rest, grad=False).total
                        - m.evaluate(Xm, topo, rest, grad=False).total) / (2 * h)
    assert np.max(np.abs(G - fd)) <= 1e-7


def test_backend_default_and_validation():
    assert EnergyModel().backend == "numba"
    with pytest.raises(ValueError):
        EnergyModel(backend="fortran")
    X, topo, rest = perturbed_dome(4)
    for backend in ("numba", "numpy"):
        with pytest.raises(ValueError):
            EnergyModel(mixed_area="voronoi", backend=backend).evaluate(X, topo, rest)


def test_non_contiguous_input():
    X, topo, rest = perturbed_dome(4)
    Xf = np.asfortranarray(X)
    a = EnergyModel().evaluate(Xf, topo, rest)
    b = EnergyModel(backend="numpy").evaluate(X, topo, rest)
    assert_same(a, b)
