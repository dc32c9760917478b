"""Analytic gradients of EnergyModel.evaluate against central finite differences.

Every term is checked on its own (the other moduli set to 0) and the full energy with and
without gap smoothing, on the relaxed L = 4 dome and on a randomly perturbed one.

Tolerance: central differences with h = 1e-6 have a truncation error h^2 |f'''| / 6, below
1e-11 here, and a rounding error of about eps |E| / h = 2.2e-16 * 10 / 1e-6 = 2e-9 (|E| is at
most ~10, dominated by the bending of the base ring). The measured mismatch is 1e-11 to 2e-9.
We allow 1e-7 + 1e-6 max|g|: 50x the rounding floor, while a wrong or missing gradient
contribution shows up at the size of the term's own gradient (>= 1e-2 for every term).
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import make_model
import simulator.energy as energy_pkg

H = 1e-6

TERMS = {
    "elastic_mu": dict(mu=1.0, lam=0.0, mu_b=0.0, pressure=0.0),
    "elastic_lam": dict(mu=0.0, lam=1.0, mu_b=0.0, pressure=0.0),
    "elastic_mu_lam": dict(mu=1.0, lam=0.7, mu_b=0.0, pressure=0.0),
    "elastic_mu_smoothed": dict(mu=1.0, lam=0.0, mu_b=0.0, pressure=0.0, gap_smoothing=1e-3),
    "bending_meyer_H0=0": dict(mu=0.0, mu_b=0.1, pressure=0.0, H0=0.0, mixed_area="meyer"),
    "bending_meyer_H0=0.05": dict(mu=0.0, mu_b=0.1, pressure=0.0, H0=0.05, mixed_area="meyer"),
    "bending_bary_H0=0": dict(mu=0.0, mu_b=0.1, pressure=0.0, H0=0.0, mixed_area="barycentric"),
    "bending_bary_H0=0.05": dict(mu=0.0, mu_b=0.1, pressure=0.0, H0=0.05, mixed_area="barycentric"),
    "pressure": dict(mu=0.0, mu_b=0.0, pressure=0.0125875),
    "full_smoothing=0": dict(gap_smoothing=0.0),
    "full_smoothing=1e-3": dict(gap_smoothing=1e-3),
    "full_barycentric_H0": dict(gap_smoothing=1e-3, mixed_area="barycentric", H0=0.05, lam=0.3),
}


def fd_grad(model, X, topo, rest, h=H):
    g = np.zeros_like(X)
    for i in range(X.shape[0]):
        for j in range(3):
            Xp = X.copy()
            Xp[i, j] += h
            Xm = X.copy()
            Xm[i, j] -= h
            g[i, j] = (model.evaluate(Xp, topo, rest, grad=False).total
                       - model.evaluate(Xm, topo, rest, grad=False).total) / (2 * h)
    return g


def check(model, X, topo, rest):
    terms = model.evaluate(X, topo, rest, grad=True)
    g = terms.grad
    assert g.shape == X.shape and np.all(np.isfinite(g))
    # the value with grad=True equals the value without
    assert terms.total == pytest.approx(model.evaluate(X, topo, rest, grad=False).total, rel=1e-14, abs=1e-15)
    gf = fd_grad(model, X, topo, rest)
    scale = np.abs(gf).max()
    assert scale > 1e-3, "degenerate check: the finite-difference gradient vanishes"
    err = np.abs(g - gf).max()
    assert err <= 1e-7 + 1e-6 * scale, f"max |g - g_fd| = {err:.3g} (max |g_fd| = {scale:.3g})"
    return terms


@pytest.fixture(scope="module", params=["relaxed", "perturbed"])
def state(request, dome4, relaxed_dome4, perturbed_dome4):
    X = relaxed_dome4 if request.param == "relaxed" else perturbed_dome4
    return X, dome4.topology, dome4.rest_shape


@pytest.mark.parametrize("name", list(TERMS))
def test_gradient_matches_finite_differences(state, name):
    X, topo, rest = state
    params = TERMS[name]
    model = make_model(**params)
    terms = check(model, X, topo, rest)
    # the switched-off terms really are off, so each check isolates its term
    if params.get("mu", 1.0) == 0 and params.get("lam", 0.0) == 0:
        assert terms.elastic == 0.0
    if params.get("mu_b", 0.1) == 0:
        assert terms.bending == 0.0
    if params.get("pressure", 0.0125875) == 0:
        assert terms.pressure == 0.0


def test_relaxed_state_is_stationary(dome4, relaxed_dome4):
    """The relaxation fixture converged: the free-vertex force is below its gtol (1e-6)."""
    g = make_model().evaluate(relaxed_dome4, dome4.topology, dome4.rest_shape).grad
    assert np.abs(g[~dome4.fixed]).max() < 1e-7
    assert np.abs(g[dome4.fixed]).max() > 1e-3  # the base ring carries the reaction forces


@pytest.mark.skipif(not hasattr(energy_pkg, "RestShape"), reason="no material-frame rest shapes")
@pytest.mark.parametrize("lam", [0.0, 0.7])
def test_material_frame_elastic_gradient(dome4, perturbed_dome4, lam):
    """Rest shapes attached to the material (RestShape), where the simulator offers them."""
    rest = energy_pkg.RestShape(dome4.rest_tensor, dome4.rest_normal)
    model = make_model(mu=1.0, lam=lam, mu_b=0.0, pressure=0.0)
    check(model, perturbed_dome4, dome4.topology, rest)
