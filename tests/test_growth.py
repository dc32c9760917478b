"""The growth law on single cells (simulator.growth.grow, noisy_rates, stress_principal).

In M's principal frame (major, minor) the law reads, per axis i (D = deviatoric stress,
D_major = -D_minor = (s_major - s_minor) / 2):
    raw_i = kappa delta_i - eta D_i delta_i,    rate_i = max(raw_i, 0),
    delta = (M - M0) / tr M0 ("strain") or M - M0 ("deformation"),
    stress = mu A (M - M0)/tr M0 ("authors") or 2 mu strain + lam tr(strain) ("paper").
All the numbers below are a handful of flops: tolerances of 1e-14 relative are rounding only.
"""
from __future__ import annotations

import numpy as np
import pytest

from simulator.growth import GrowthLaw, grow, noise_draw, noisy_rates, stress_principal


def one(shape, rest, area=2.6, kappa=0.1, **law):
    law = GrowthLaw(**{"noise": 0.0, **law})
    return grow(np.array([shape], float), np.array([rest], float), np.array([area], float),
                np.array([kappa], float), law)


REST = (0.60, 0.50)


# ---------------------------------------------------------------------------------------
# Lockhart part (eta = 0) and the positive part
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("driver", ["strain", "deformation"])
def test_eta0_growth_is_kappa_times_strain(driver):
    shape = (0.66, 0.52)
    kappa = 0.3
    st = one(shape, REST, kappa=kappa, eta=0.0, driver=driver)
    diff = np.subtract(shape, REST)
    delta = diff / sum(REST) if driver == "strain" else diff
    np.testing.assert_allclose(st.rate[0], kappa * delta, rtol=1e-14)
    np.testing.assert_allclose(st.rest_shape[0], np.add(REST, kappa * delta), rtol=1e-14)
    np.testing.assert_allclose(st.strain[0], diff / sum(REST), rtol=1e-14)
    # stiffness modulation is 0 without feedback
    np.testing.assert_allclose(st.stiffness[0], 0.0, atol=1e-15)


@pytest.mark.parametrize("eta", [0.0, 3.0])
def test_no_shrinking_under_compression(eta):
    """Both axes compressed and equally strained relative to M0: nothing may shrink or grow.

    With eta = 0 a compressed cell keeps its rest shape exactly (the (.)_+ of the law).
    """
    shape = (0.54, 0.45)  # 10% below the rest shape on both axes: isotropic strain, D = 0
    st = one(shape, REST, eta=eta)
    assert np.all(st.rate_raw[0] < 0)
    np.testing.assert_array_equal(st.rate[0], 0.0)
    np.testing.assert_array_equal(st.rest_shape[0], REST)


def test_rest_shape_never_decreases():
    rng = np.random.default_rng(3)
    n = 2000
    rest = rng.uniform(0.3, 1.2, size=(n, 2))
    shape = rest * rng.uniform(0.7, 1.3, size=(n, 2))
    law = GrowthLaw(eta=8.0, noise=0.0)
    st = grow(shape, rest, rng.uniform(1, 4, n), rng.uniform(0.05, 0.5, n), law)
    assert np.all(st.rate >= 0)
    assert np.all(st.rest_shape >= rest)
    np.testing.assert_array_equal(st.rate, np.maximum(st.rate_raw, 0.0))
    assert (st.rate_raw < 0).any() and (st.rate_raw > 0).any()  # both branches exercised


@pytest.mark.parametrize("negative_axis", [0, 1])
def test_positive_part_clamps_only_the_negative_direction(negative_axis):
    shape = list(REST)
    shape[negative_axis] -= 0.05   # compressed along this axis
    shape[1 - negative_axis] += 0.08
    st = one(tuple(shape), REST, kappa=0.2, eta=0.0)
    pos = 1 - negative_axis
    assert st.rate_raw[0, negative_axis] < 0
    assert st.rate[0, negative_axis] == 0.0
    assert st.rest_shape[0, negative_axis] == REST[negative_axis]
    # the other axis keeps its full Lockhart rate, untouched by the clamp
    assert st.rate[0, pos] == pytest.approx(0.2 * 0.08 / sum(REST), rel=1e-14)
    assert st.rate[0, pos] == st.rate_raw[0, pos]


# ---------------------------------------------------------------------------------------
# Stress feedback
# ---------------------------------------------------------------------------------------
ETAS = np.linspace(0.0, 6.0, 25)


def test_feedback_formula_and_stiffness():
    shape, area, kappa, eta = (0.70, 0.53), 2.6, 0.1, 4.0
    st = one(shape, REST, area=area, kappa=kappa, eta=eta)
    s = sum(REST)
    eps = np.subtract(shape, REST) / s
    sig = area * eps                      # authors' stress, mu = 1
    D = 0.5 * (sig[0] - sig[1]) * np.array([1.0, -1.0])
    np.testing.assert_allclose(st.stress[0], sig, rtol=1e-14)
    np.testing.assert_allclose(st.rate_raw[0], kappa * eps - eta * D * eps, rtol=1e-13)
    # stiffness modulation E~ = (lockhart - raw)/lockhart = eta D / kappa, independent of strain
    np.testing.assert_allclose(st.stiffness[0], eta * D / kappa, rtol=1e-12)
    # undefined where there is no deformation
    st0 = one(REST, REST, eta=eta)
    assert np.all(np.isnan(st0.stiffness[0]))
    np.testing.assert_array_equal(st0.rate[0], 0.0)


def test_paper_stress_variant():
    shape = np.array([[0.70, 0.53]])
    rest = np.array([REST])
    eps = (shape - rest) / rest.sum()
    law = GrowthLaw(stress="paper", mu=1.5, lam=0.4)
    sig = stress_principal(shape, rest, np.array([7.0]), law)
    np.testing.assert_allclose(sig, 2 * 1.5 * eps + 0.4 * eps.sum(), rtol=1e-14)  # no area factor


def test_tension_growth_turns_orthogonal_to_larger_stress():
    """Both axes in tension, the major one more: growth_minor / growth_major rises with eta."""
    shape = (0.72, 0.53)   # strain 0.109 (major) vs 0.027 (minor)
    ratios, major, minor = [], [], []
    # the major axis stops at eta* = kappa / D_major = 0.1 / 0.107 ~ 0.93
    for eta in np.linspace(0.0, 1.5, 31):
        st = one(shape, REST, eta=eta)
        major.append(st.rate[0, 0])
        minor.append(st.rate[0, 1])
        ratios.append(st.rate[0, 1] / st.rate[0, 0] if st.rate[0, 0] > 0 else np.inf)
    major, minor, ratios = map(np.array, (major, minor, ratios))
    live = major > 0
    assert live.sum() >= 15 and not live[-1]
    assert np.all(np.diff(ratios[live]) > 0)    # strictly monotone while the major axis grows
    assert np.all(live[:np.argmin(live)])       # ... and once it stops, it stays stopped
    assert np.all(np.diff(minor) > 0)           # growth along the less-stressed axis rises
    assert np.all(np.diff(major) <= 0)          # ... and falls along the more-stressed one
    assert major[-1] == 0.0 and ratios[0] == pytest.approx(0.027 / 0.109, rel=0.02)


def test_feedback_term_is_even_in_the_stress_sign():
    """Paper, 'Feedback model and compressive stress': the feedback answers compression as it
    answers tension. With shape = M0 -/+ d the strain, stress and D all flip sign, so
    eta D delta does not: raw(+) + raw(-) = -2 eta D delta, raw(+) - raw(-) = 2 kappa delta."""
    d = np.array([0.09, 0.02])
    for eta in (0.0, 1.0, 5.0):
        sp = one(tuple(np.add(REST, d)), REST, eta=eta)
        sm = one(tuple(np.subtract(REST, d)), REST, eta=eta)
        eps = d / sum(REST)
        D = 0.5 * 2.6 * (eps[0] - eps[1]) * np.array([1.0, -1.0])
        np.testing.assert_allclose(sp.rate_raw[0] + sm.rate_raw[0], -2 * eta * D * eps, atol=1e-16)
        np.testing.assert_allclose(sp.rate_raw[0] - sm.rate_raw[0], 2 * 0.1 * eps, rtol=1e-13)


def test_compression_growth_turns_orthogonal_to_larger_stress():
    """Both axes in compression, the major one more (larger |stress|): with rising eta the cell
    starts to grow along the other axis and that growth increases (fig:compressiveFeedback);
    the more-compressed axis never grows."""
    shape = (0.51, 0.49)   # strain -0.082 (major) vs -0.009 (minor)
    minor = np.array([one(shape, REST, eta=eta).rate[0, 1] for eta in ETAS])
    major = np.array([one(shape, REST, eta=eta).rate[0, 0] for eta in ETAS])
    np.testing.assert_array_equal(major, 0.0)
    assert minor[0] == 0.0                       # no feedback: compression, no growth
    assert minor[-1] > 0.0
    assert np.all(np.diff(minor) >= 0)
    onset = np.argmax(minor > 0)
    assert np.all(np.diff(minor[onset - 1:]) > 0)  # strictly rising once it has started
    # it mirrors the tension case: same |D delta| -> same feedback-driven rate
    shape_t = tuple(2 * np.array(REST) - np.array(shape))
    st_t = one(shape_t, REST, eta=ETAS[-1])
    st_c = one(shape, REST, eta=ETAS[-1])
    assert st_c.rate_raw[0, 1] + st_t.rate_raw[0, 1] == pytest.approx(
        -2 * ETAS[-1] * 0.5 * 2.6 * (st_c.strain[0, 1] - st_c.strain[0, 0]) * st_c.strain[0, 1], rel=1e-12)


def test_mixed_tension_compression_feedback_reduces_both_axes():
    """Documents the law outside the paper's two pictures: with tension along one axis and
    compression along the other, D delta >= 0 on both axes, so feedback only removes growth:
    the tensile axis grows less as eta rises, even when the compressive stress is larger."""
    shape = (0.52, 0.51)   # major compressed (-0.073), minor stretched (+0.009)
    minor = np.array([one(shape, REST, eta=eta).rate[0, 1] for eta in ETAS])
    assert minor[0] > 0
    assert np.all(np.diff(minor) <= 0) and minor[-1] < minor[0]


def test_eta_rescales_with_stress():
    """Only the product eta * stress enters: doubling the area (authors' stress ~ A) equals
    doubling eta."""
    shape = (0.70, 0.53)
    a = one(shape, REST, area=2.0, eta=3.0)
    b = one(shape, REST, area=4.0, eta=1.5)
    np.testing.assert_allclose(a.rate, b.rate, rtol=1e-14)


# ---------------------------------------------------------------------------------------
# Noise
# ---------------------------------------------------------------------------------------
def test_noisy_rates_bounds_and_reproducibility():
    kappa = np.repeat([0.1, 0.5], 5000)
    rates = lambda seed, dt=1.0: noisy_rates(kappa, 0.1, noise_draw(len(kappa), 0.1, np.random.default_rng(seed)), dt)
    r1, r2, r3 = rates(42), rates(42), rates(43)
    assert np.all(r1 >= 0.9 * kappa) and np.all(r1 <= 1.1 * kappa)
    np.testing.assert_array_equal(r1, r2)
    assert not np.array_equal(r1, r3)
    # multiplicative uniform: gamma = r/kappa - 1 ~ U(-0.1, 0.1), mean 0, var 0.01/3
    g = r1 / kappa - 1
    assert abs(g.mean()) < 4 * np.sqrt(0.01 / 3 / len(g))
    assert g.var() == pytest.approx(0.01 / 3, rel=0.05)
    assert g.min() < -0.099 and g.max() > 0.099  # the whole interval is used
    # each cell gets its own draw
    assert len(np.unique(r1[:5000])) == 5000
    # noise = 0 returns kappa itself (a copy)
    assert noise_draw(len(kappa), 0.0, np.random.default_rng(0)) is None
    r0 = noisy_rates(kappa, 0.0, None)
    np.testing.assert_array_equal(r0, kappa)
    r0[0] = -1
    assert kappa[0] == 0.1


def test_noise_is_white_in_time():
    """Over a unit of time, n steps of dt = 1/n accumulate the variance of one dt = 1 step."""
    kappa = np.full(20000, 0.5)
    rng = np.random.default_rng(7)
    one = noisy_rates(kappa, 0.1, noise_draw(len(kappa), 0.1, rng), 1.0) - kappa
    quarter = sum(0.25 * (noisy_rates(kappa, 0.1, noise_draw(len(kappa), 0.1, rng), 0.25) - kappa)
                  for _ in range(4))
    assert quarter.var() == pytest.approx(one.var(), rel=0.05)
    # amplitude capped at 1: rates never turn negative however small dt is
    tiny = noisy_rates(kappa, 0.5, noise_draw(len(kappa), 0.5, rng), 1e-4)
    assert tiny.min() >= 0 and tiny.max() <= 2 * 0.5


# ---------------------------------------------------------------------------------------
# Time step
# ---------------------------------------------------------------------------------------
def test_dt_scaling():
    shape = np.array([[0.70, 0.53]])
    rest = np.array([REST])
    area, kappa = np.array([2.6]), np.array([0.1])
    law = GrowthLaw(eta=2.0, noise=0.0)
    # one step is exactly linear in dt for a fixed strain
    r1 = grow(shape, rest, area, kappa, law, dt=1.0)
    for dt in (0.5, 0.1, 2.0):
        rdt = grow(shape, rest, area, kappa, law, dt=dt)
        np.testing.assert_allclose(rdt.rest_shape - rest, dt * (r1.rest_shape - rest), rtol=1e-13)
        np.testing.assert_array_equal(rdt.rate, r1.rate)
    # two half steps with the shape frozen approach one full step, with an O(dt^2) gap
    gaps = []
    for dt in (0.4, 0.2, 0.1, 0.05):
        full = grow(shape, rest, area, kappa, law, dt=dt).rest_shape
        half = grow(shape, rest, area, kappa, law, dt=dt / 2).rest_shape
        half = grow(shape, half, area, kappa, law, dt=dt / 2).rest_shape
        gaps.append(np.abs(half - full).max())
    gaps = np.array(gaps)
    assert gaps[0] > 1e-6
    np.testing.assert_allclose(gaps[:-1] / gaps[1:], 4.0, rtol=0.1)
