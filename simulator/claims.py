"""The paper's 16 claims, each turned into a measured quantity and a test.

:func:`evaluate` returns one row per claim: what was measured, the paper's value or
direction, the test applied, the measured value and whether it passes. A failed claim is a
finding, not an error; a claim whose runs are missing or stopped early says so.
The tests are fixed here, before looking at any result, and are never tuned to pass.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from . import analysis, geometry, growth
from .tissue import Topology


def _by(runs, key):
    out = {}
    for r in runs:
        out.setdefault(key(r), []).append(r)
    return dict(sorted(out.items()))


def _at(runs, column, area):
    """Replicate mean of a summary column at tissue area ``area``."""
    vals = [analysis.value_at_area(r.summary, column, area) for r in runs]
    return float(np.nanmean(vals)) if np.isfinite(vals).any() else float("nan")


def _mean_over(runs, column, a0, a1, n=20):
    g = np.linspace(a0, a1, n)
    vals = [np.nanmean(analysis.on_area_grid(r.summary, g, [column])[column]) for r in runs]
    return float(np.nanmean(vals))


def _rho(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    if ok.sum() == 2:
        return float(np.sign(np.diff(y[ok])[0] * np.diff(x[ok])[0]))
    return float(spearmanr(x[ok], y[ok]).statistic)


def _row(n, claim, quantity, paper, test, measured, ok, note=""):
    return {"claim": n, "statement": claim, "quantity": quantity, "paper": paper, "test": test,
            "measured": measured, "pass": bool(ok) if ok is not None else False,
            "note": note}


def wall_shrink_change(n_steps: int = 5) -> float:
    """Largest relative change of the shape-matrix eigenvalues of a hexagon whose one wall
    shrinks to nothing (its two vertices meet at the wall's midpoint), cf. fig:cellDistorted2d."""
    ang = np.deg2rad(30 + 60 * np.arange(6))
    X = np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], axis=1)
    topo = Topology.from_polygons([np.arange(6)], 6)
    base = None
    worst = 0.0
    for t in np.linspace(0, 1, n_steps):
        Y = X.copy()
        mid = 0.5 * (X[0] + X[1])
        Y[0] = X[0] + t * (mid - X[0])
        Y[1] = X[1] + t * (mid - X[1])
        C, _ = geometry.centroids(Y, topo)
        sc = geometry.shape_matrix(Y, C, topo)
        eig = np.array([0.5 * (sc.trace + sc.gap), 0.5 * (sc.trace - sc.gap)]).ravel()
        area_scale = sc.area[0] ** 2
        eig = eig / area_scale  # compare shapes, not sizes
        if base is None:
            base = eig
        worst = max(worst, float(np.max(np.abs(eig - base) / base)))
    return worst


def compression_response(etas=(0.0, 2.0, 4.0, 8.0)) -> list[float]:
    """Growth along the less-compressed axis / along the more-compressed axis of a single
    cell under biaxial compression, for rising eta (cf. fig:compressiveFeedback)."""
    rest = np.array([[1.0, 1.0]])
    shape = np.array([[0.80, 0.95]])     # compressed, more along the first axis
    out = []
    for e in etas:
        law = growth.GrowthLaw(eta=e, noise=0.0, stress="paper")
        g = growth.grow(shape, rest, np.array([1.0]), np.array([0.5]), law)
        out.append(float(g.rate_raw[0, 1] - g.rate_raw[0, 0]))
    return out


def evaluate(runs: dict, params: dict, table_s2: pd.DataFrame) -> pd.DataFrame:
    """All claims. ``runs`` maps grid names to lists of RunData (see workflow/rules/figures.smk)."""
    f = params["figures"]
    a0, a1 = f["area_start"], f["area_stop"]
    fe = f["feedback_eta"]
    rows = []
    eta = _by(runs["eta"], lambda r: r.eta)
    etas = list(eta)
    e0, emax = etas[0], etas[-1]
    efb = fe if fe in eta else emax

    # 1 uniform growth: no bulge
    uni = runs["uniform"]
    rise_u = _at(uni, "height", a1) - _at(uni, "height", a0)
    ctrl_u = _at(uni, "height_control", a1) - _at(uni, "height_control", a0)
    rise_p = _at(eta[e0], "height", a1) - _at(eta[e0], "height", a0)
    rows.append(_row(1, "Uniform kappa: the dome grows without a bulge",
                     "height rise of the primordium patch minus that of the control patch, uniform kappa, "
                     "relative to the rise at r_g 4.8",
                     "no bulge", "(rise - control rise) / rise(r_g 4.8, eta 0) < 0.25",
                     (rise_u - ctrl_u) / rise_p, (rise_u - ctrl_u) / rise_p < 0.25))

    # 2 h and A_p rise with r_g (eta 0)
    rg = _by(runs["rg"], lambda r: r.rates[0])
    kf = list(rg)
    h = [_at(rg[k], "height", a1) for k in kf]
    ap = [_at(rg[k], "area_primordium", a1) for k in kf]
    rho_h, rho_a = _rho(kf, h), _rho(kf, ap)
    rows.append(_row(2, "Height at a given A_T rises with r_g; so does primordial area (eta = 0)",
                     "Spearman rho of h(A_T end) and A_p(A_T end) against kappa_f", "rising",
                     "both rho > 0.8", f"{rho_h:.2f}, {rho_a:.2f}", rho_h > 0.8 and rho_a > 0.8))

    # 3 equal r_g pairs: same h(A_T)
    diffs = []
    for key in ("equal96", "equal48"):
        pair = runs[key]
        by = _by(pair, lambda r: r.rates)
        g = np.linspace(a0, a1, 20)
        curves = [np.nanmean([analysis.on_area_grid(r.summary, g, ["height"])["height"] for r in v], axis=0)
                  for v in by.values()]
        rise = [c - c[0] for c in curves]
        diffs.append(float(np.nanmax(np.abs(rise[0] - rise[1])) / max(np.nanmax(np.abs(rise[1])), 1e-12)))
    rows.append(_row(3, "Two rate pairs with the same r_g give the same h(A_T) curve",
                     "max |h1 - h2| rise difference over the A_T range / max rise, for the x0.5 and x1 pairs",
                     "same curve", "both < 0.15", ", ".join(f"{d:.3f}" for d in diffs), max(diffs) < 0.15))

    # 4 h rises with eta, A_p nearly unchanged
    h_eta = [_at(eta[e], "height", a1) for e in etas]
    ap_eta = [_at(eta[e], "area_primordium", a1) for e in etas]
    spread = (np.nanmax(ap_eta) - np.nanmin(ap_eta)) / np.nanmean(ap_eta)
    rho = _rho(etas, h_eta)
    rows.append(_row(4, "At r_g 4.8, h rises with eta while the primordial area stays nearly unchanged",
                     "Spearman rho of h(A_T end) vs eta; relative spread of A_p(A_T end) over eta",
                     "h rising, A_p ~constant", "rho > 0.8 and spread < 0.10",
                     f"rho {rho:.2f}, spread {spread:.3f}", rho > 0.8 and spread < 0.10))

    # 5 boundary stresses
    so = [_mean_over(eta[e], "boundary_stress_orthoradial", a0 + 0.5 * (a1 - a0), a1) for e in etas]
    sr = [_mean_over(eta[e], "boundary_stress_radial", a0 + 0.5 * (a1 - a0), a1) for e in etas]
    gap = np.array(so) - np.array(sr)
    rho_gap = _rho(etas, gap)
    sr_end = _at(eta[emax], "boundary_stress_radial", a1)
    ok5 = all(g > 0 for g in gap) and rho_gap > 0.8 and sr_end < 0
    rows.append(_row(5, "Boundary cells: orthoradial stress stays high, radial falls, the gap grows with eta; "
                        "radial stress turns compressive at high eta",
                     "sigma_o - sigma_r (mean over the second half of growth) per eta; sigma_r at A_T end, max eta",
                     "gap > 0 and rising; sigma_r < 0 at high eta", "all gaps > 0, rho > 0.8, sigma_r(end) < 0",
                     f"gaps {np.round(gap, 4).tolist()}, sigma_r {sr_end:.4f}", ok5))

    # 6 boundary growth falls with eta; boundary area stops growing
    gb = [_mean_over(eta[e], "boundary_growth_radial", a0 + 0.5 * (a1 - a0), a1)
          + _mean_over(eta[e], "boundary_growth_orthoradial", a0 + 0.5 * (a1 - a0), a1) for e in etas]
    ab = [(_at(eta[e], "area_boundary", a1) - _at(eta[e], "area_boundary", a0)) for e in etas]
    rho_g = _rho(etas, gb)
    ok6 = rho_g < -0.8 and ab[-1] < 0.25 * ab[0]
    rows.append(_row(6, "Boundary growth falls with eta and nearly stops; the boundary area stops growing",
                     "Spearman rho of boundary growth (g_r + g_o, second half) vs eta; boundary area gain at max "
                     "eta / at eta 0", "falling; ~0 gain", "rho < -0.8 and gain ratio < 0.25",
                     f"rho {rho_g:.2f}, gain ratio {ab[-1] / ab[0] if ab[0] else float('nan'):.3f}", ok6))

    # 7 dh/dA and anisotropy rise with eta and saturate
    from .plots.main import anisotropy_points

    pts = anisotropy_points(runs["eta"], params).groupby("eta").mean(numeric_only=True).reset_index()
    r1, r2 = _rho(pts["eta"], pts["dh_dA"]), _rho(pts["eta"], pts["stress_anisotropy"])
    d = pts["dh_dA"].to_numpy()
    e = pts["eta"].to_numpy()
    sat = (len(e) >= 3 and (d[-1] - d[-2]) / (e[-1] - e[-2]) < (d[1] - d[0]) / (e[1] - e[0]))
    rows.append(_row(7, "Height growth rate and boundary stress anisotropy both rise with eta and saturate",
                     "Spearman rho of dh/dA_T and of the anisotropy vs eta; slope of dh/dA_T in eta, last vs "
                     "first interval", "rising, saturating", "both rho > 0.8 and last slope < first slope",
                     f"rho {r1:.2f}, {r2:.2f}; saturating {bool(sat)}", r1 > 0.8 and r2 > 0.8 and sat))

    # 8 boundary Gaussian curvature
    k0 = _mean_over(eta[e0], "boundary_gaussian_curvature", a0 + 0.5 * (a1 - a0), a1)
    kf_ = _mean_over(eta[efb], "boundary_gaussian_curvature", a0 + 0.5 * (a1 - a0), a1)
    rows.append(_row(8, "Boundary Gaussian curvature becomes negative (saddle) with feedback; positive without",
                     f"mean boundary K over the second half of growth, eta {e0:g} and {efb:g}",
                     "K(eta 0) > 0 > K(feedback)", "K0 > 0 and K_feedback < 0", f"{k0:.4g}, {kf_:.4g}",
                     k0 > 0 and kf_ < 0))

    # 9 roundness
    rb = [_at(eta[e], "roundness_boundary", a1) for e in etas]
    rp = [_at(eta[e], "roundness_primordium", a1) for e in etas]
    rm = [_at(eta[e], "roundness_meristem", a1) for e in etas]
    rho_b = _rho(etas, rb)
    sp = max((np.nanmax(x) - np.nanmin(x)) / np.nanmean(x) for x in (rp, rm))
    rows.append(_row(9, "Boundary cells get less round with eta; primordium and meristem cells do not",
                     "Spearman rho of boundary roundness vs eta; largest relative spread of primordium and "
                     "meristem roundness", "boundary falling, others flat", "rho < -0.8 and spread < 0.02",
                     f"rho {rho_b:.2f}, spread {sp:.4f}", rho_b < -0.8 and sp < 0.02))

    # 10 stiffness modulation at feedback
    cells = runs.get("cells_eta", [])
    fb = [r for r in cells if r.eta == efb]
    if fb:
        c = pd.concat([r.cells for r in fb])
        b = c[c["region"] == 1]
        eo = float(b["stiffness_orthoradial"].mean())
        er = float(b["stiffness_radial"].mean())
        emax_o = float(b.groupby("cell")["stiffness_orthoradial"].mean().max())
        rows.append(_row(10, "With feedback, boundary stiffness E~ rises orthoradially (up to ~4x) and falls radially",
                         f"mean E~_o and E~_r of boundary cells over growth, eta {efb:g}; largest per-cell mean E~_o",
                         "E~_o > 0 (up to ~4), E~_r < 0", "E~_o > 0 and E~_r < 0",
                         f"{eo:.3g}, {er:.3g}; max {emax_o:.3g}", eo > 0 and er < 0))
    else:
        rows.append(_row(10, "E~ claim", "missing runs", "", "", float("nan"), False, "no cell data"))

    # 11 r_g 4.8 with eta 8 reaches the height r_g 9.6 reaches without feedback
    h_fb = _at(eta[efb], "height", a1)
    hi = _by(runs["equal96"], lambda r: r.rates)
    h96 = float(np.nanmean([_at(v, "height", a1) for v in hi.values()]))
    rel = abs(h_fb - h96) / h96
    rows.append(_row(11, "r_g 4.8 with eta 8 reaches the height r_g 9.6 reaches without feedback (paper h = 1.6)",
                     "h(A_T end): r_g 4.8 eta 8 vs the r_g 9.6 pairs at eta 0", "equal, h = 1.6",
                     "relative difference < 0.15", f"{h_fb:.3f} vs {h96:.3f} (rel {rel:.2f})", rel < 0.15,
                     "the paper's absolute h = 1.6 is reported, not tested"))

    # 12 Table S2
    t = table_s2.sort_values("input_ratio")
    low = t[(t["input_ratio"] >= 1) & (t["input_ratio"] <= 3)]
    track = float(np.nanmax(np.abs(low["r_g"] - low["input_ratio"]) / low["input_ratio"])) if len(low) else np.nan
    top = float(t["r_g"].iloc[-1])
    rows.append(_row(12, "Fitted r_g tracks kappa_f/kappa_s up to ~3 and saturates near 10 by ratio 19",
                     "max relative deviation of r_g from kappa_f/kappa_s for ratios 1..3; r_g at the largest ratio",
                     "tracks; ~10 at ratio 19", "deviation < 0.2 and r_g(max) < 0.8 x max ratio",
                     f"{track:.3f}; r_g {top:.2f} at ratio {t['input_ratio'].iloc[-1]:.0f}",
                     track < 0.2 and top < 0.8 * float(t["input_ratio"].iloc[-1])))

    # 13 bending
    bend = _by(runs["bending"], lambda r: (r.eta, float(r.scene["mechanics"]["mu_b"])))
    ok13, parts = True, []
    for e in sorted({k[0] for k in bend}):
        mus = sorted(k[1] for k in bend if k[0] == e)
        hs = [_at(bend[(e, m)], "height", a1) for m in mus]
        rho_m = _rho(mus, hs)
        parts.append(f"eta {e:g}: rho {rho_m:.2f}")
        ok13 &= rho_m < -0.8
    e_set = sorted({k[0] for k in bend})
    for m in sorted({k[1] for k in bend}):
        if len(e_set) > 1:
            ok13 &= _at(bend[(e_set[-1], m)], "height", a1) > _at(bend[(e_set[0], m)], "height", a1)
    rows.append(_row(13, "Lower bending stiffness gives faster primordium growth; the trend with eta holds",
                     "Spearman rho of h(A_T end) vs mu_b at each eta; h(eta max) > h(eta 0) at each mu_b",
                     "falling with mu_b", "rho < -0.8 at each eta and eta trend at each mu_b", "; ".join(parts), ok13))

    # 14 trends survive nu = 0.375 and division
    msgs, ok14 = [], True
    for key in ("poisson", "division"):
        by = _by(runs[key], lambda r: r.eta)
        es = list(by)
        hh = [_at(by[x], "height", a1) for x in es]
        gg = [_mean_over(by[x], "boundary_stress_orthoradial", a0 + 0.5 * (a1 - a0), a1)
              - _mean_over(by[x], "boundary_stress_radial", a0 + 0.5 * (a1 - a0), a1) for x in es]
        r_h, r_s = _rho(es, hh), _rho(es, gg)
        msgs.append(f"{key}: rho_h {r_h:.2f}, rho_gap {r_s:.2f}")
        ok14 &= r_h > 0.8 and r_s > 0.8
    rows.append(_row(14, "The trends of claims 4-6 survive nu = 0.375 and cell division",
                     "Spearman rho of h and of sigma_o - sigma_r vs eta, Poisson and division runs", "rising",
                     "all rho > 0.8", "; ".join(msgs), ok14))

    # 15 wall shrinking
    w = wall_shrink_change()
    rows.append(_row(15, "The shape matrix barely changes when a wall shrinks to nothing",
                     "largest relative change of M's eigenvalues (per area^2) of a hexagon as one wall shrinks to 0",
                     "barely changes", "< 0.10", w, w < 0.10))

    # 16 compression
    resp = compression_response()
    rising = all(b > a for a, b in zip(resp, resp[1:]))
    rows.append(_row(16, "Feedback answers compression as tension: growth turns orthogonal to the larger |stress|",
                     "single cell under biaxial compression: growth along the less-compressed axis minus along "
                     "the more-compressed axis, eta = 0, 2, 4, 8", "rising with eta", "strictly rising",
                     ", ".join(f"{x:.3g}" for x in resp), rising))
    out = pd.DataFrame(rows)
    stopped = {k: [r.folder.name for r in v if getattr(r, "stopped_early", False)] for k, v in runs.items()}
    notes = "; ".join(f"{k}: {len(v)} run(s) stopped early" for k, v in stopped.items() if v)
    if notes:
        out.attrs["stopped"] = notes
    return out


def to_markdown(claims: pd.DataFrame) -> str:
    """A short summary: one line per claim with the verdict."""
    n = int(claims["pass"].sum())
    lines = [f"# Claims of the paper, checked by simulation: {n} of {len(claims)} hold", ""]
    if claims.attrs.get("stopped"):
        lines += [f"Runs that stopped before the end of the A_T range: {claims.attrs['stopped']}.", ""]
    for r in claims.rename(columns={"pass": "passed"}).itertuples(index=False):
        verdict = "holds" if r.passed else "does NOT hold"
        lines.append(f"{r.claim}. **{verdict}** - {r.statement}. Measured: {r.measured} "
                     f"(test: {r.test}; paper: {r.paper}).{(' ' + r.note) if r.note else ''}")
    return "\n".join(lines) + "\n"
