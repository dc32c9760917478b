"""The claim checks on synthetic runs whose numbers are known in closed form.

Every run below is a table of exact functions of the tissue area A_T (linear in A_T, so the
interpolation of the claims is exact) or of time (exponentials, so the fitted rates are
the inputs). Each test sets one quantity, reads the claim's number back and checks that the
verdict flips on the right side of the threshold.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from simulator import claims as C
from simulator.variants import claims_matrix, matrix_markdown, render_matrix

ROOT = Path(__file__).resolve().parents[1]
A0, A1 = 666.0, 850.0


@dataclass
class FakeRun:
    summary: pd.DataFrame
    scene: dict
    cells: pd.DataFrame = field(default_factory=pd.DataFrame)
    folder: Path = Path("fake")
    stopped_early: bool = False
    status: dict = field(default_factory=lambda: {"status": "complete", "message": ""})

    @property
    def eta(self):
        return float(self.scene["growth"]["eta"])

    @property
    def rates(self):
        return float(self.scene["growth"]["kappa_f"]), float(self.scene["growth"]["kappa_s"])


def run(eta=0.0, kf=0.5, ks=0.1, mu_b=0.1, seed=1, h_end=0.6, ap_end=50.0, rg=None, **end):
    """A run whose columns go linearly from their start to ``end`` values over A_T 666-850;
    the mean cell areas grow as exp(k t) with k = (kf*, ks*) so that r_g = rg (default kf/ks)."""
    n = 47
    A = np.linspace(A0, A1, n)
    s = (A - A0) / (A1 - A0)
    t = np.linspace(0, 100, n)
    rg = kf / ks if rg is None else rg
    vals = {"height": (0.0, h_end), "height_control": (0.0, 0.0), "area_primordium": (20.0, ap_end),
            "area_boundary": (100.0, 130.0), "boundary_stress_orthoradial": (0.1, 0.2),
            "boundary_stress_radial": (0.1, 0.05), "boundary_growth_radial": (0.01, 0.01),
            "boundary_growth_orthoradial": (0.02, 0.02), "boundary_gaussian_curvature": (0.001, 0.001),
            "roundness_boundary": (0.9, 0.9), "roundness_primordium": (0.9, 0.9), "roundness_meristem": (0.9, 0.9),
            "boundary_stress_anisotropy": (0.0, 0.1)}
    for k, v in end.items():
        vals[k] = v if isinstance(v, tuple) else (vals[k][0], v)
    df = pd.DataFrame({"step": np.arange(n), "time": t, "area_total": A,
                       **{k: a + (b - a) * s for k, (a, b) in vals.items()},
                       "mean_area_primordium": 2.6 * np.exp(0.001 * rg * t), "mean_area_meristem": 2.6 * np.exp(0.001 * t)})
    scene = {"seed": seed, "growth": {"eta": eta, "kappa_f": kf, "kappa_s": ks}, "mechanics": {"mu_b": mu_b}}
    cells = pd.DataFrame({"step": [0, 0], "cell": [0, 1], "region": [1, 1],
                          "stiffness_orthoradial": [0.5, 1.0], "stiffness_radial": [-0.2, -0.1]})
    return FakeRun(df, scene, cells)


def params():
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    return {"figures": {**cfg["figures"], "area_start": A0, "area_stop": A1, "area_points": 10},
            "claims": cfg["claims"], "seeds": [1]}


ETAS = [0.0, 1.0, 2.0, 4.0, 8.0, 16.0]


def paper_like(**over):
    """A set of runs under which every claim holds; ``over`` replaces grids."""
    eta = [run(eta=e, h_end=0.6 + 0.05 * e - 0.001 * e * e, rg=5.0,
               boundary_stress_radial=0.05 - 0.01 * e, boundary_stress_orthoradial=0.2 + 0.01 * e,
               boundary_growth_radial=0.01 / (1 + e), boundary_growth_orthoradial=0.02 / (1 + e),
               area_boundary=(100.0, 130.0 if e < 8 else 112.0), boundary_gaussian_curvature=0.001 - 0.0005 * e,
               roundness_boundary=0.9 - 0.01 * e, boundary_stress_anisotropy=(0.0, 0.1 + 0.01 * e - 0.0003 * e * e))
           for e in ETAS]
    eta[-1].summary.loc[eta[-1].summary.index[-24:], "area_boundary"] = 112.0   # late-phase arrest at eta >= 8
    eta[-2].summary.loc[eta[-2].summary.index[-24:], "area_boundary"] = 112.0
    kfs = [0.05, 0.1, 0.15, 0.25, 0.5, 0.75, 0.95]
    rg_fit = {0.05: 1.0, 0.1: 2.0, 0.15: 3.0, 0.25: 4.8, 0.5: 8.0, 0.75: 9.6, 0.95: 10.3}
    rg = [run(kf=k, ks=0.05, h_end=0.3 + k, ap_end=30 + 40 * k, rg=rg_fit[k]) for k in kfs]
    runs = {"eta": eta, "cells_eta": eta, "rg": rg,
            "equal96": [run(kf=0.5, ks=0.05, h_end=1.2), run(kf=1.0, ks=0.1, h_end=1.21)],
            "equal48": [run(kf=0.25, ks=0.05, h_end=0.6), run(kf=0.5, ks=0.1, h_end=0.6)],
            "uniform": [run(kf=0.5, ks=0.5, h_end=0.01)],
            "bending": [run(eta=e, mu_b=m, h_end=(1 + e / 8) * (1 - m)) for e in (0.0, 8.0) for m in (0.02, 0.1, 0.2)],
            "poisson": [run(eta=e, h_end=0.6 + 0.05 * e, boundary_stress_orthoradial=0.2 + 0.01 * e) for e in (0, 4, 8, 16)],
            "division": [run(eta=e, h_end=0.6 + 0.05 * e, boundary_stress_orthoradial=0.2 + 0.01 * e) for e in (0, 8)]}
    # claim 11: r_g 4.8 eta 8 must reach the height of kappa_f 0.75 (fitted r_g 9.6)
    runs["rg"][kfs.index(0.75)] = run(kf=0.75, ks=0.05, h_end=eta[4].summary["height"].iloc[-1], ap_end=60, rg=9.6)
    runs.update(over)
    return runs


def by_claim(rows):
    return {r["claim"]: r for r in rows}


def test_all_run_claims_hold_on_paper_like_runs():
    """Every claim read from runs holds; claim 15 needs no run (see its own test)."""
    rows = by_claim(C.evaluate_at(paper_like(), params(), A1))
    assert sorted(rows) == list(range(1, max(18, len(rows) + 1)))   # the paper's 17, then any of ours
    failing = {k: (r["binding"], r["value"], r["threshold"]) for k, r in rows.items() if not r["pass"] and k != 15}
    assert not failing


@pytest.mark.parametrize("spread, holds", [(0.05, True), (0.15, False)])
def test_claim4_area_spread_is_range_over_eta0_value(spread, holds):
    runs = paper_like()
    runs["eta"] = [run(eta=e, h_end=0.6 + 0.1 * e, ap_end=50.0 * (1 + spread * e / 16)) for e in ETAS]
    r = by_claim(C.evaluate_at(runs, params(), A1))[4]
    assert r["value"] == pytest.approx(spread, rel=1e-9)
    assert r["pass"] is holds


@pytest.mark.parametrize("rg_high, holds", [(5.2, True), (5.8, False)])
def test_claim17_rg_spread_from_the_fits(rg_high, holds):
    runs = paper_like()
    runs["eta"] = [run(eta=e, rg=5.0 if e < 8 else rg_high) for e in ETAS]
    r = by_claim(C.evaluate_at(runs, params(), A1))[17]
    assert r["value"] == pytest.approx((rg_high - 5.0) / 5.0, rel=1e-4)
    assert r["pass"] is holds


def test_claim11_compares_with_the_run_of_fitted_rg_nearest_9_6():
    runs = paper_like()
    h8 = runs["eta"][4].summary["height"].iloc[-1]
    runs["rg"][5] = run(kf=0.75, ks=0.05, h_end=h8 * 1.3, rg=9.7)    # nearest 9.6: 30 % off
    r = by_claim(C.evaluate_at(runs, params(), A1))[11]
    assert r["value"] == pytest.approx(0.3 / 1.3, rel=1e-9)
    assert not r["pass"]
    assert "kappa_f 0.75" in r["measured"]


def test_claim5_radial_stress_must_be_compressive_at_every_high_eta():
    runs = paper_like()
    runs["eta"][-1] = run(eta=16.0, h_end=1.0, boundary_stress_radial=0.01, boundary_stress_orthoradial=0.5)
    r = by_claim(C.evaluate_at(runs, params(), A1))[5]
    assert not r["pass"] and r["binding"] == "sigma_r(eta 16)"
    assert r["value"] == pytest.approx(0.01)


def test_claim6_reads_the_late_phase_only():
    """The whole-run boundary-area gain is large, but it stops in the late phase: holds."""
    runs = paper_like()
    r = by_claim(C.evaluate_at(runs, params(), A1))[6]
    assert r["pass"]
    runs["eta"][4] = run(eta=8.0, h_end=1.0, boundary_growth_radial=0.001, boundary_growth_orthoradial=0.002)
    r = by_claim(C.evaluate_at(runs, params(), A1))[6]
    # linear area gain 30 over 666-850: late gain 30 * 50 / 184 against eta 0's (the same): ratio 1
    assert not r["pass"] and r["value"] == pytest.approx(1.0)


def test_claim15_numbers_have_their_closed_forms():
    """Regular hexagon (circumradius 1): the texture tensor is isotropic (1/2, 1/2). With the
    wall v0-v1 shrunk to its midpoint, sum e e^T = [[3.375, -sqrt(3)/8], [., 3.125]], trace 6.5,
    so its eigenvalues are 1/2 +- 0.5/13: a relative change of exactly 1/13."""
    assert C.wall_tensor_change() == pytest.approx(1 / 13, rel=1e-9)
    r = by_claim(C.evaluate_at(paper_like(), params(), A1))[15]
    assert r["value"] == pytest.approx(C.wall_shrink_change() * 13, rel=1e-9)


def two_seeds(seed2_eta):
    """Seed 1: the paper-like runs; seed 2: the same, with its eta sweep replaced by
    ``seed2_eta`` (a list of runs, one per eta). Returns (seed 1's runs, both seeds' runs)."""
    a, b = paper_like(), paper_like()
    for runs, seed in ((a, 1), (b, 2)):
        for v in runs.values():
            for r in v:
                r.scene["seed"] = seed
    b["eta"] = seed2_eta
    both = {k: a[k] + b[k] for k in a}
    both["cells_eta"] = both["eta"]
    return a, both


def test_seed_spread_and_report_area():
    p = params()
    _, both = two_seeds([run(eta=e, seed=2, h_end=0.6 + 0.1 * e, ap_end=50.0 * (1 + 0.2 * e / 16)) for e in ETAS])
    out = C.evaluate(both, p)
    r4 = out.set_index("claim").loc[4]
    assert r4["seeds"] == 2 and r4["seeds_passing"] == 1
    assert r4["value_max"] == pytest.approx(0.2, rel=1e-6)
    assert "measured_report_area" in out and out["pass_report_area"].dtype == bool
    md = C.to_markdown(out)
    row4 = next(line for line in md.splitlines() if line.startswith("| 4 |"))
    assert "**does NOT hold**" in row4 and "| 1/2 |" in row4   # the mean fails; one seed of two passes


def test_matrix_and_heat_map(tmp_path):
    ok = C.evaluate(paper_like(), params())
    bad = ok.copy()
    bad.loc[bad["claim"] == 4, ["pass", "verdict"]] = [False, "fails"]
    runs = pd.DataFrame({"status": ["complete", "stopped"]})
    m = claims_matrix({"a": ok, "b": bad}, {"a": runs, "b": runs})
    tot = m.groupby("variant")["pass"].sum()
    assert tot["a"] == tot["b"] + 1
    md = matrix_markdown(m, "a")
    n = len(ok)   # the paper's 17, and any claim of ours
    assert f"**{tot['a']} / {n}**" in md and f"**{tot['b']} / {n}**" in md and "1 of 2" in md
    # a claim within its cross-kernel tolerance is marginal: written so, not counted as holding
    near = ok.copy()
    near.loc[near["claim"] == 4, "verdict"] = "marginal"
    mm = claims_matrix({"a": near}, {"a": runs})
    md_near = matrix_markdown(mm, "a")
    row4 = next(line for line in md_near.splitlines() if line.startswith("| 4 |"))
    assert row4.split("|")[2].strip().startswith("marginal (")
    assert f"**{tot['a'] - 1} / {n}** (1 marginal)" in md_near
    render_matrix(mm, str(tmp_path / "near.png"), "a")
    assert "| claim | a (default) | b |" in md
    md = matrix_markdown(m, "a", diagnostic=["b"], paper_grids=["a"])
    assert "| claim | a (default, paper grids) | b (diagnostic) |" in md
    render_matrix(m, str(tmp_path / "m.png"), "a", diagnostic=["b"])
    assert (tmp_path / "m.png").stat().st_size > 1000


def test_binding_part_is_a_failing_one_even_when_undefined():
    parts = [C._part("a", 1.0, ">", 0.8), C._part("b", float("nan"), "<", 0.0), C._part("c", 0.9, ">", 0.8)]
    row = C._claim(7, "s", "q", "p", parts, "m")
    assert not row["pass"] and row["binding"] == "b"
    parts = [C._part("a", 1.0, ">", 0.8), C._part("c", 0.85, ">", 0.8)]
    row = C._claim(7, "s", "q", "p", parts, "m")
    assert row["pass"] and row["binding"] == "c" and row["margin"] == pytest.approx(0.05)


def test_ci_configuration_judges_with_the_paper_thresholds():
    """config/ci.yaml repeats the thresholds (a config file cannot include another): they
    must be the paper configuration's, value for value."""
    paper = yaml.safe_load((ROOT / "config/config.yaml").read_text())["claims"]["thresholds"]
    ci = yaml.safe_load((ROOT / "config/ci.yaml").read_text())["claims"]["thresholds"]
    assert {k: v["value"] for k, v in ci.items()} == {k: v["value"] for k, v in paper.items()}


def test_seed_spread_reads_the_same_part_in_every_seed():
    """Seed 2 binds on another part than the seed mean: its number for the mean's binding part
    still enters the spread (claim 4: the A_p spread of both seeds)."""
    p = params()
    # seed 2: h falls with eta (rho binds), A_p spread 0.2
    a, both = two_seeds([run(eta=e, seed=2, h_end=1.0 - 0.02 * e, ap_end=50.0 * (1 + 0.2 * e / 16)) for e in ETAS])
    r4 = C.evaluate(both, p).set_index("claim").loc[4]
    assert r4["binding"] == "A_p spread"
    assert r4["value_max"] == pytest.approx(0.2, rel=1e-6) and np.isfinite(r4["value_sd"])
    assert "parts" not in C.evaluate(a, p)


def test_feedback_claims_on_a_reduced_grid_match_the_full_evaluation():
    """claims.feedback_claims (the authors'-relaxation study's grid: eta 0 and 8 and claim 11's
    reference) gives the rows evaluate_at gives when the eta grid holds only those runs."""
    runs = paper_like()
    h8 = runs["eta"][4].summary["height"].iloc[-1]
    runs["eta"] = [runs["eta"][0], run(eta=8.0, h_end=h8, ap_end=58.0, rg=6.5)]   # A_p 50 -> 58, r_g 5 -> 6.5
    runs["rg"][5] = run(kf=0.75, ks=0.05, h_end=h8 * 1.1, rg=9.6)
    full = by_claim(C.evaluate_at(runs, params(), A1))
    T = {k: float(v["value"]) for k, v in params()["claims"]["thresholds"].items()}
    reduced = by_claim(C.feedback_claims({0.0: [runs["eta"][0]], 8.0: [runs["eta"][1]]}, 8.0, [runs["rg"][5]], A1, T))
    assert sorted(reduced) == [4, 11, 17]
    for n in (4, 11, 17):
        assert reduced[n]["value"] == full[n]["value"] and reduced[n]["pass"] == full[n]["pass"]
    assert reduced[4]["value"] == pytest.approx(0.16, rel=1e-9) and not reduced[4]["pass"]
    assert reduced[11]["value"] == pytest.approx(0.1 / 1.1, rel=1e-9) and reduced[11]["pass"]
    assert reduced[17]["value"] == pytest.approx(0.3, rel=1e-4) and not reduced[17]["pass"]
