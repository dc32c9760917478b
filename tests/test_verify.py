"""The verification arithmetic (simulator.verify) on synthetic series with known limits."""
import numpy as np
import pandas as pd
import pytest

from simulator.verify import cheapest_within, errors_against_reference, extrapolate_time_step, observed_order

H0, A0, R0 = 1.5, 60.0, 8.5


def _series():
    rows = []
    for dt in (1.0, 0.5, 0.25, 0.125):          # Euler: first order
        rows.append({"case": f"euler_dt{dt:g}", "dt": dt, "integrator": "euler", "gtol": 1e-6,
                     "height": H0 * (1 + 0.02 * dt), "area_primordium": A0 * (1 - 0.01 * dt),
                     "r_g": R0 * (1 + 0.015 * dt), "seconds": 10 / dt})
    for dt in (8.0, 4.0, 2.0):                   # Heun: second order
        rows.append({"case": f"heun_dt{dt:g}", "dt": dt, "integrator": "heun", "gtol": 1e-6,
                     "height": H0 * (1 + 5e-5 * dt ** 2), "area_primordium": A0, "r_g": R0, "seconds": 3 / dt})
    for g, e in ((1e-3, 0.01), (1e-4, 0.004)):   # tolerance at Euler dt = 1 (its dt error is 2 %)
        rows.append({"case": f"gtol_euler{g:g}", "dt": 1.0, "integrator": "euler", "gtol": g,
                     "height": H0 * (1 + 0.02 + e), "area_primordium": A0, "r_g": R0, "seconds": 1.0})
    # a loose tolerance whose error (-1.8 %) cancels Euler's +2 %: within 1 % by luck, and fastest
    rows.append({"case": "gtol_euler0.01", "dt": 1.0, "integrator": "euler", "gtol": 1e-2,
                 "height": H0 * (1 + 0.002), "area_primordium": A0, "r_g": R0, "seconds": 0.1})
    for g, e, sec in ((1e-3, 0.006, 0.2), (1e-4, 0.001, 0.3)):   # tolerance at Heun dt = 8 (0.32 %)
        rows.append({"case": f"gtol_heun{g:g}", "dt": 8.0, "integrator": "heun", "gtol": g,
                     "height": H0 * (1 + 32e-4 + e), "area_primordium": A0, "r_g": R0, "seconds": sec})
    return pd.DataFrame(rows)


def test_errors_are_against_the_richardson_limit_and_orders_are_observed():
    d = errors_against_reference(_series())
    assert np.allclose(d["height_ref"], H0) and np.allclose(d["area_primordium_ref"], A0)
    e = d.set_index("case")
    assert e.loc["euler_dt1", "height_error"] == pytest.approx(0.02)
    assert e.loc["heun_dt8", "height_error"] == pytest.approx(32e-4)
    # the tolerance series sits on top of the dt error of its stepping
    assert e.loc["gtol_euler0.0001", "height_error"] == pytest.approx(0.024)
    assert observed_order(d, "dt_euler") == pytest.approx(1.0, abs=1e-9)
    assert observed_order(d, "dt_heun") == pytest.approx(2.0, abs=1e-9)
    # robustly within 1 %: not the lucky cancellation (gtol_euler0.01, 0.2 % in 0.1 s), not
    # gtol_heun0.001 (its tolerance alone moves h by 0.6 % > half of 1 %), but gtol_heun0.0001
    assert cheapest_within(d, "height", 0.01)["case"] == "gtol_heun0.0001"
    assert cheapest_within(d, "height", 0.01, margin=1.0)["case"] == "gtol_heun0.001"
    assert cheapest_within(d, "height", 1e-12).empty


def test_unknown_case_names_are_refused():
    d = _series()
    d.loc[0, "case"] = "mystery"
    with pytest.raises(ValueError, match="unknown work-precision cases"):
        errors_against_reference(d)


def test_time_step_extrapolation_recovers_the_limit_of_each_order():
    from simulator.verify import extrapolate_time_step

    rows = []
    for a, h0 in ((800.0, 0.8), (850.0, 2.4)):
        rows += [{"case": f"e{dt}", "integrator": "euler", "dt": dt, "area_total": a, "height": h0 + 0.03 * dt}
                 for dt in (1.0, 0.5)]
        rows += [{"case": f"h{dt}", "integrator": "heun", "dt": dt, "area_total": a, "height": h0 - 0.002 * dt ** 2}
                 for dt in (8.0, 4.0, 2.0)]
    d = extrapolate_time_step(pd.DataFrame(rows))
    for a, h0 in ((800.0, 0.8), (850.0, 2.4)):
        s = d[d["area_total"] == a]
        np.testing.assert_allclose(s["height_ref_euler"], h0, rtol=1e-12)
        np.testing.assert_allclose(s["height_ref_heun"], h0, rtol=1e-12)
    e8 = d[(d["case"] == "h8.0") & (d["area_total"] == 800.0)]["error_vs_heun_ref"].iloc[0]
    assert e8 == pytest.approx(0.002 * 64 / 0.8)
    with pytest.raises(ValueError, match="two euler time steps"):
        extrapolate_time_step(pd.DataFrame([r for r in rows if r["case"] != "e0.5"]))
