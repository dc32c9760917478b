"""The paper's 17 claims, each turned into a measured quantity and a test.

:func:`evaluate` returns one row per claim: what was measured, the paper's value or
direction, the test applied, the measured value and whether it passes. A failed claim is a
finding, not an error; a claim whose runs are missing or stopped early says so.
The tests are fixed here, before looking at any result, and are never tuned to pass.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from . import analysis
from .claim_probes import compression_response, wall_shrink_change, wall_tensor_change  # noqa: F401 (claims 15, 16)
from .layout import run_label


def _by(runs, key):
    out = {}
    for r in runs:
        out.setdefault(key(r), []).append(r)
    return dict(sorted(out.items()))


def _at(runs, column, area):
    """Replicate mean of a summary column at tissue area ``area``."""
    vals = [analysis.value_at_area(r.summary, column, area) for r in runs]
    return float(np.nanmean(vals)) if np.isfinite(vals).any() else float("nan")


def _rho(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    if ok.sum() == 2:
        return float(np.sign(np.diff(y[ok])[0] * np.diff(x[ok])[0]))
    return float(spearmanr(x[ok], y[ok]).statistic)


def _part(name, value, op, threshold):
    """One test of a claim: ``value op threshold``; margin > 0 where it holds."""
    value = float(value)
    ok = bool(np.isfinite(value) and (value > threshold if op == ">" else value < threshold))
    margin = (value - threshold) if op == ">" else (threshold - value)
    return {"name": name, "value": value, "op": op, "threshold": float(threshold), "ok": ok,
            "margin": float(margin) if np.isfinite(value) else float("nan")}


def _claim(n, statement, quantity, paper, parts, measured, note=""):
    """A claim row: it holds when every part holds; its value is the part closest to failing."""
    ok = all(p["ok"] for p in parts)
    # the binding part: a failing one if any (an undefined number fails first), else the closest
    pool = [p for p in parts if not p["ok"]] or parts
    undefined = [p for p in pool if not np.isfinite(p["margin"])]
    bind = undefined[0] if undefined else min(pool, key=lambda p: p["margin"] / max(abs(p["threshold"]), 1.0))
    return {"claim": n, "statement": statement, "quantity": quantity, "paper": paper,
            "test": " and ".join(f"{p['name']} {p['op']} {p['threshold']:g}" for p in parts),
            "measured": measured, "binding": bind["name"], "op": bind["op"], "value": bind["value"],
            "threshold": bind["threshold"], "margin": bind["margin"], "pass": ok, "note": note,
            "parts": {p["name"]: p["value"] for p in parts}}


def _fmt(x, digits=3):
    return "nan" if not np.isfinite(x) else f"{x:.{digits}g}"


def _thresholds(params):
    return {k: float(v["value"]) for k, v in params["claims"]["thresholds"].items()}


def evaluate_at(runs: dict, params: dict, area: float) -> list[dict]:
    """Every claim, read at the tissue area ``area`` (the paper's A_T = 850 snapshot, or the
    A_T = 800 reported beside it), on the replicate mean of whatever runs are given.

    ``runs`` maps grid names (``eta``, ``rg``, ``equal96``, ``equal48``, ``bending``,
    ``poisson``, ``division``, ``uniform``, ``cells_eta``) to lists of RunData;
    ``params["claims"]`` holds the reference points and the thresholds (config.yaml).
    """
    f, c = params["figures"], params["claims"]
    T = _thresholds(params)
    a0, a1 = f["area_start"], area
    late0 = min(c["late_phase"][0], a1 - 1e-9)
    fe = float(f["feedback_eta"])
    eta = _by(runs["eta"], lambda r: r.eta)
    etas = list(eta)
    e0 = etas[0]
    efb = fe if fe in eta else etas[-1]
    high = [e for e in c["high_feedback_eta"] if e in eta] or [etas[-1]]
    rows = []

    # 1 uniform growth: no bulge
    uni = runs["uniform"]
    rise_u = _at(uni, "height", a1) - _at(uni, "height", a0)
    ctrl_u = _at(uni, "height_control", a1) - _at(uni, "height_control", a0)
    rise_p = _at(eta[e0], "height", a1) - _at(eta[e0], "height", a0)
    v1 = (rise_u - ctrl_u) / rise_p
    rows.append(_claim(1, "Uniform kappa: the dome grows without a bulge",
                       "height rise of the primordium patch minus that of the control patch, uniform kappa, "
                       "relative to the rise at r_g 4.8 (eta 0)", "no bulge",
                       [_part("relative bulge", v1, "<", T["c1_relative_bulge"])], _fmt(v1)))

    # 2 h and A_p rise with r_g (eta 0)
    rg = _by(runs["rg"], lambda r: r.rates[0])
    kf = list(rg)
    rho_h = _rho(kf, [_at(rg[k], "height", a1) for k in kf])
    rho_a = _rho(kf, [_at(rg[k], "area_primordium", a1) for k in kf])
    rows.append(_claim(2, "Height at a given A_T rises with r_g; so does primordial area (eta = 0)",
                       "Spearman rho of h and of A_p against kappa_f", "rising",
                       [_part("rho(h)", rho_h, ">", T["c2_rho"]), _part("rho(A_p)", rho_a, ">", T["c2_rho"])],
                       f"rho(h) {_fmt(rho_h, 2)}, rho(A_p) {_fmt(rho_a, 2)}"))

    # 3 equal r_g pairs: same h(A_T)
    diffs = []
    g = np.linspace(a0, a1, 20)
    for key in ("equal96", "equal48"):
        by = _by(runs[key], lambda r: r.rates)
        curves = [np.nanmean([analysis.on_area_grid(r.summary, g, ["height"])["height"] for r in v], axis=0)
                  for v in by.values()]
        rise = [cv - cv[0] for cv in curves]
        diffs.append(float(np.nanmax(np.abs(rise[0] - rise[1])) / max(np.nanmax(np.abs(rise[1])), 1e-12)))
    rows.append(_claim(3, "Two rate pairs with the same r_g give the same h(A_T) curve",
                       "largest difference of the height rise over the A_T range / largest rise, x0.5 and x1 pairs",
                       "same curve", [_part("difference r_g 9.6 pair", diffs[0], "<", T["c3_curve_difference"]),
                                      _part("difference r_g 4.8 pair", diffs[1], "<", T["c3_curve_difference"])],
                       ", ".join(_fmt(d) for d in diffs)))

    # 4 h rises with eta, A_p nearly unchanged
    rows.append(claim_4(eta, a1, T))

    # 5 boundary stresses at the snapshot
    so = np.array([_at(eta[e], "boundary_stress_orthoradial", a1) for e in etas])
    sr = np.array([_at(eta[e], "boundary_stress_radial", a1) for e in etas])
    gap = so - sr
    rho_gap = _rho(etas, gap)
    sr_high = {e: sr[etas.index(e)] for e in high}
    rows.append(_claim(5, "Boundary cells: orthoradial stress stays high, radial falls, the gap grows with eta; "
                          "radial stress turns compressive at high eta",
                       f"sigma_o - sigma_r of boundary cells per eta; sigma_r at high eta ({', '.join(f'{e:g}' for e in high)})",
                       "gap > 0 and rising; sigma_r < 0 at high eta",
                       [_part("smallest gap", np.nanmin(gap), ">", 0.0), _part("rho(gap)", rho_gap, ">", T["c5_rho"])]
                       + [_part(f"sigma_r(eta {e:g})", v, "<", 0.0) for e, v in sr_high.items()],
                       f"gaps {', '.join(_fmt(x) for x in gap)}; rho {_fmt(rho_gap, 2)}; sigma_r at high eta "
                       + ", ".join(_fmt(v) for v in sr_high.values())))

    # 6 boundary growth falls with eta; the boundary area stops growing in the late phase
    gb = [_at(eta[e], "boundary_growth_radial", a1) + _at(eta[e], "boundary_growth_orthoradial", a1) for e in etas]
    late = {e: _at(eta[e], "area_boundary", a1) - _at(eta[e], "area_boundary", late0) for e in etas}
    rho_g = _rho(etas, gb)
    ratios = {e: late[e] / late[e0] if late[e0] else float("nan") for e in high}
    rows.append(_claim(6, "Boundary growth falls with eta and nearly stops; the boundary area stops growing",
                       f"Spearman rho of boundary growth g_r + g_o vs eta; boundary-area gain over the late phase "
                       f"(A_T {late0:g}-{a1:g}) at high eta / at eta 0", "falling; ~0 late gain",
                       [_part("rho(growth)", rho_g, "<", -T["c6_rho"])]
                       + [_part(f"late gain ratio eta {e:g}", v, "<", T["c6_late_gain_ratio"]) for e, v in ratios.items()],
                       f"rho {_fmt(rho_g, 2)}; late gain ratio " + ", ".join(f"eta {e:g}: {_fmt(v)}" for e, v in ratios.items())))

    # 7 dh/dA and anisotropy rise with eta and saturate
    from .plots.main import anisotropy_points

    pts = anisotropy_points(runs["eta"], params).groupby("eta").mean(numeric_only=True).reset_index()
    r1, r2 = _rho(pts["eta"], pts["dh_dA"]), _rho(pts["eta"], pts["stress_anisotropy"])
    d, e = pts["dh_dA"].to_numpy(), pts["eta"].to_numpy()
    first = (d[1] - d[0]) / (e[1] - e[0]) if len(e) >= 2 else float("nan")
    last = (d[-1] - d[-2]) / (e[-1] - e[-2]) if len(e) >= 3 else float("nan")
    rows.append(_claim(7, "Height growth rate and boundary stress anisotropy both rise with eta and saturate",
                       "Spearman rho of dh/dA_T and of the anisotropy vs eta; slope of dh/dA_T in eta, last interval "
                       "minus first", "rising, saturating",
                       [_part("rho(dh/dA_T)", r1, ">", T["c7_rho"]), _part("rho(anisotropy)", r2, ">", T["c7_rho"]),
                        _part("last - first slope", last - first, "<", 0.0)],
                       f"rho {_fmt(r1, 2)}, {_fmt(r2, 2)}; slopes first {_fmt(first)}, last {_fmt(last)}"))

    # 8 boundary Gaussian curvature at the snapshot
    k0 = _at(eta[e0], "boundary_gaussian_curvature", a1)
    kfb = _at(eta[efb], "boundary_gaussian_curvature", a1)
    rows.append(_claim(8, "Boundary Gaussian curvature becomes negative (saddle) with feedback; positive without",
                       f"mean boundary K, eta {e0:g} and {efb:g}", "K(eta 0) > 0 > K(feedback)",
                       [_part(f"K(eta {e0:g})", k0, ">", 0.0), _part(f"K(eta {efb:g})", kfb, "<", 0.0)],
                       f"{_fmt(k0)}, {_fmt(kfb)}"))

    # 9 roundness: the boundary falls, the others stay (relative to the boundary's change)
    rb = np.array([_at(eta[e], "roundness_boundary", a1) for e in etas])
    rp = np.array([_at(eta[e], "roundness_primordium", a1) for e in etas])
    rm = np.array([_at(eta[e], "roundness_meristem", a1) for e in etas])
    rho_b = _rho(etas, rb)
    drop_b = float(np.nanmax(rb) - np.nanmin(rb))
    rel = max(float(np.nanmax(x) - np.nanmin(x)) for x in (rp, rm)) / drop_b if drop_b > 0 else float("nan")
    rows.append(_claim(9, "Boundary cells get less round with eta; primordium and meristem cells do not",
                       "Spearman rho of boundary roundness vs eta; largest range of primordium or meristem roundness "
                       "over eta / range of the boundary's", "boundary falling, others unchanged",
                       [_part("rho(R_boundary)", rho_b, "<", -T["c9_rho"]),
                        _part("others' range / boundary's", rel, "<", T["c9_relative_range"])],
                       f"rho {_fmt(rho_b, 2)}, relative range {_fmt(rel)}"))

    # 10 stiffness modulation at feedback
    fb = [r for r in runs.get("cells_eta", []) if r.eta == efb]
    if fb:
        cc = pd.concat([r.cells for r in fb])
        b = cc[cc["region"] == 1]
        eo, er = float(b["stiffness_orthoradial"].mean()), float(b["stiffness_radial"].mean())
        emax_o = float(b.groupby("cell")["stiffness_orthoradial"].mean().max())
        rows.append(_claim(10, "With feedback, boundary stiffness E~ rises orthoradially (up to ~4x) and falls radially",
                           f"mean E~_o and E~_r of boundary cells over growth, eta {efb:g}; largest per-cell mean E~_o",
                           "E~_o > 0 (up to ~4), E~_r < 0",
                           [_part("E~_o", eo, ">", 0.0), _part("E~_r", er, "<", 0.0)],
                           f"{_fmt(eo)}, {_fmt(er)}; max {_fmt(emax_o)}", "the ~4x is reported, not tested"))
    else:
        rows.append(_claim(10, "E~ claim", "missing runs", "", [_part("E~_o", float("nan"), ">", 0.0)], "no cell data"))

    # 11 r_g 4.8 with eta 8 reaches the height of the eta-0 run whose fitted r_g is nearest 9.6
    fits = {k: float(np.nanmean([analysis.fitted_growth_ratio(r.summary)["r_g"] for r in v])) for k, v in rg.items()}
    k_ref = min(fits, key=lambda k: abs(fits[k] - c["rg_reference"]))
    rows.append(claim_11(eta[efb], efb, rg[k_ref], a1, T, c["rg_reference"],
                         f"kappa_f {k_ref:g}, fitted r_g {_fmt(fits[k_ref])}"))

    # 12 Table S2
    from .tables import table_s2

    t = table_s2(runs["rg"]).sort_values("input_ratio")
    low = t[(t["input_ratio"] >= 1) & (t["input_ratio"] <= 3)]
    track = float(np.nanmax(np.abs(low["r_g"] - low["input_ratio"]) / low["input_ratio"])) if len(low) else np.nan
    top, top_ratio = float(t["r_g"].iloc[-1]), float(t["input_ratio"].iloc[-1])
    rows.append(_claim(12, "Fitted r_g tracks kappa_f/kappa_s up to ~3 and saturates near 10 by ratio 19",
                       "largest relative deviation of r_g from kappa_f/kappa_s for ratios 1..3; r_g / ratio at the "
                       "largest ratio", "tracks; ~10 at ratio 19",
                       [_part("deviation up to 3", track, "<", T["c12_tracking"]),
                        _part("r_g / ratio at the top", top / top_ratio, "<", T["c12_saturation"])],
                       f"{_fmt(track)}; r_g {_fmt(top)} at ratio {top_ratio:g}"))

    # 13 bending
    bend = _by(runs["bending"], lambda r: (r.eta, float(r.scene["mechanics"]["mu_b"])))
    parts13, txt = [], []
    e_set = sorted({k[0] for k in bend})
    for e_ in e_set:
        mus = sorted(k[1] for k in bend if k[0] == e_)
        rho_m = _rho(mus, [_at(bend[(e_, m)], "height", a1) for m in mus])
        parts13.append(_part(f"rho(h, mu_b) eta {e_:g}", rho_m, "<", -T["c13_rho"]))
        txt.append(f"eta {e_:g}: rho {_fmt(rho_m, 2)}")
    if len(e_set) > 1:
        gain = min(_at(bend[(e_set[-1], m)], "height", a1) - _at(bend[(e_set[0], m)], "height", a1)
                   for m in sorted({k[1] for k in bend}))
        parts13.append(_part("smallest h gain with eta", gain, ">", 0.0))
        txt.append(f"smallest h gain {_fmt(gain)}")
    rows.append(_claim(13, "Lower bending stiffness gives faster primordium growth; the trend with eta holds",
                       "Spearman rho of h vs mu_b at each eta; h(eta max) - h(eta 0) at each mu_b",
                       "falling with mu_b", parts13, "; ".join(txt)))

    # 14 trends survive nu = 0.375 and division
    parts14, msgs = [], []
    for key in ("poisson", "division"):
        by = _by(runs[key], lambda r: r.eta)
        es = list(by)
        r_h = _rho(es, [_at(by[x], "height", a1) for x in es])
        r_s = _rho(es, [_at(by[x], "boundary_stress_orthoradial", a1) - _at(by[x], "boundary_stress_radial", a1)
                        for x in es])
        parts14 += [_part(f"{key} rho(h)", r_h, ">", T["c14_rho"]), _part(f"{key} rho(gap)", r_s, ">", T["c14_rho"])]
        msgs.append(f"{key}: rho_h {_fmt(r_h, 2)}, rho_gap {_fmt(r_s, 2)}")
    rows.append(_claim(14, "The trends of claims 4-6 survive nu = 0.375 and cell division",
                       "Spearman rho of h and of sigma_o - sigma_r vs eta, Poisson and division runs", "rising",
                       parts14, "; ".join(msgs)))

    # 15 wall shrinking: the shape matrix against a wall-based shape measure
    w_m, w_wall = wall_shrink_change(), wall_tensor_change()
    rel15 = w_m / w_wall
    rows.append(_claim(15, "The shape matrix barely changes when a wall shrinks to nothing",
                       "relative change of M's eigenvalues (per area^2) of a hexagon as one wall shrinks to 0, over "
                       "that of the wall-based texture tensor", "barely changes (wall-based measures do)",
                       [_part("M change / wall-tensor change", rel15, "<", T["c15_relative_change"])],
                       f"{_fmt(w_m)} / {_fmt(w_wall)} = {_fmt(rel15)}"))

    # 16 compression, under the runs' growth law (params["growth_law"]: the paper's unless a law beyond it)
    gl = params.get("growth_law") or {}
    resp = compression_response(law=gl.get("law", "paper"), law_params=gl.get("law_params"))
    step = min(b - a for a, b in zip(resp, resp[1:]))
    rows.append(_claim(16, "Feedback answers compression as tension: growth turns orthogonal to the larger |stress|",
                       "single cell under biaxial compression: growth along the less-compressed axis minus along "
                       "the more-compressed axis, eta = 0, 2, 4, 8", "rising with eta",
                       [_part("smallest rise", step, ">", 0.0)], ", ".join(_fmt(x) for x in resp)))

    # 17 feedback leaves the fitted growth ratio unchanged
    rows.append(claim_17(eta, T))
    return rows


def claim_4(eta: dict, area: float, T: dict) -> dict:
    """Claim 4 on the r_g 4.8 runs ``eta`` (eta -> replicate runs, rising eta; the first is the
    reference), read at tissue area ``area``, with the thresholds ``T``."""
    etas = list(eta)
    h_eta = [_at(eta[e], "height", area) for e in etas]
    ap_eta = [_at(eta[e], "area_primordium", area) for e in etas]
    spread = (np.nanmax(ap_eta) - np.nanmin(ap_eta)) / ap_eta[0]
    rho = _rho(etas, h_eta)
    return _claim(4, "At r_g 4.8, h rises with eta while the primordial area stays nearly unchanged",
                  "Spearman rho of h vs eta; (max - min) of A_p over eta / A_p(eta 0)",
                  "h rising, A_p ~constant",
                  [_part("rho(h)", rho, ">", T["c4_rho"]), _part("A_p spread", spread, "<", T["c4_area_spread"])],
                  f"rho {_fmt(rho, 2)}, A_p spread {_fmt(spread)} "
                  f"(h {', '.join(_fmt(x) for x in h_eta)}; A_p {', '.join(_fmt(x) for x in ap_eta)})")


def claim_11(feedback: list, eta_feedback: float, reference: list, area: float, T: dict,
             rg_reference: float, reference_note: str) -> dict:
    """Claim 11: the r_g 4.8 runs at ``eta_feedback`` against the eta-0 ``reference`` runs (the
    fitted r_g nearest ``rg_reference``, described by ``reference_note``), at tissue area ``area``."""
    h_fb = _at(feedback, "height", area)
    h_ref = _at(reference, "height", area)
    rel11 = abs(h_fb - h_ref) / h_ref
    return _claim(11, "r_g 4.8 with eta 8 reaches the height r_g 9.6 reaches without feedback (paper h = 1.6)",
                  f"h: r_g 4.8 eta {eta_feedback:g} vs the eta-0 run of fitted r_g nearest {rg_reference:g}",
                  "equal, h = 1.6", [_part("relative difference", rel11, "<", T["c11_relative_difference"])],
                  f"{_fmt(h_fb)} vs {_fmt(h_ref)} ({reference_note})",
                  "the paper's absolute h = 1.6 is reported, not tested")


def claim_17(eta: dict, T: dict) -> dict:
    """Claim 17 on the r_g 4.8 runs ``eta`` (eta -> replicate runs; the first is the reference)."""
    rgs = [float(np.nanmean([analysis.fitted_growth_ratio(r.summary)["r_g"] for r in eta[e_]])) for e_ in eta]
    sp17 = (np.nanmax(rgs) - np.nanmin(rgs)) / rgs[0]
    return _claim(17, "Feedback leaves the growth rates of primordium and meristem unaffected (r_g fixed)",
                  "(max - min) of the fitted r_g over eta / r_g(eta 0), r_g 4.8 rates", "r_g fixed",
                  [_part("r_g spread", sp17, "<", T["c17_rg_spread"])],
                  f"spread {_fmt(sp17)} (r_g {', '.join(_fmt(x) for x in rgs)})")


def feedback_claims(eta: dict, eta_feedback: float, reference: list, area: float, T: dict,
                    rg_reference: float = 9.6) -> list[dict]:
    """Claims 4, 11 and 17, the three the locking decides, on a grid of one's own.

    Parameters
    ----------
    eta : dict
        eta -> replicate runs (objects with a ``summary`` table) at the r_g 4.8 rates, rising
        eta, eta 0 first.
    eta_feedback : float
        The eta of claim 11's feedback run (a key of ``eta``).
    reference : list
        Claim 11's eta-0 runs at the rates whose fitted r_g is near ``rg_reference``.
    area : float
        The tissue area the claims are read at (A_T 850 on the L = 10 dome).
    T : dict
        The thresholds, ``config.yaml``'s ``claims.thresholds`` values by name.
    """
    fit = float(np.nanmean([analysis.fitted_growth_ratio(r.summary)["r_g"] for r in reference]))
    return [claim_4(eta, area, T),
            claim_11(eta[eta_feedback], eta_feedback, reference, area, T, rg_reference,
                     f"fitted r_g {_fmt(fit)}"),
            claim_17(eta, T)]


def _seeds(runs: dict) -> list[int]:
    return sorted({int(r.scene["seed"]) for v in runs.values() for r in v})


def evaluate(runs: dict, params: dict, table_s2: pd.DataFrame | None = None,
             variant: str | None = None) -> pd.DataFrame:
    """All claims at the paper's snapshot (``figures.area_stop``, A_T = 850), judged on the
    replicate mean, with the value at ``claims.report_area`` (A_T = 800) and the spread of
    each claim's binding number over the seeds beside it. ``table_s2`` is not needed (the
    claim recomputes it from the runs, per seed) and kept for the call signature.

    With ``claims.kernel_spread`` set (a tolerance table measured across OpenBLAS kernel sets,
    :mod:`simulator.reproducibility`), a claim whose margin lies within its cross-kernel
    tolerance of the threshold gets the verdict ``marginal``; ``variant`` (default: the
    config's default variant) picks the table's rows. Without it, ``verdict`` is ``holds`` or
    ``fails`` as ``pass`` says."""
    a1, a_rep = params["figures"]["area_stop"], params["claims"]["report_area"]
    main = pd.DataFrame(evaluate_at(runs, params, a1))
    rep = pd.DataFrame(evaluate_at(runs, params, a_rep))
    main["measured_report_area"] = rep["measured"].to_numpy()
    main["pass_report_area"] = rep["pass"].to_numpy()
    seeds = _seeds(runs)
    main["seeds"] = len(seeds)
    if len(seeds) > 1:
        per = []
        for s in seeds:
            sub = {k: [r for r in v if int(r.scene["seed"]) == s] for k, v in runs.items()}
            rows = pd.DataFrame(evaluate_at(sub, params, a1))
            per.append(rows.set_index("claim"))
        # the seed mean's binding part, read by name in every seed (a seed may bind elsewhere)
        vals = np.array([[p.loc[c_, "parts"].get(bind, np.nan) for p in per]
                         for c_, bind in zip(main["claim"], main["binding"])], float)
        main["value_sd"] = np.nanstd(vals, axis=1, ddof=1) if vals.shape[1] > 1 else 0.0
        main["value_min"] = np.nanmin(vals, axis=1)
        main["value_max"] = np.nanmax(vals, axis=1)
        main["seeds_passing"] = [int(sum(bool(p.loc[c_, "pass"]) for p in per)) for c_ in main["claim"]]
    else:
        main["value_sd"], main["value_min"], main["value_max"] = np.nan, main["value"], main["value"]
        main["seeds_passing"] = main["pass"].astype(int)
    stopped = {k: [run_label(r.folder) for r in v if getattr(r, "stopped_early", False)] for k, v in runs.items()}
    notes = "; ".join(f"{k}: {len(v)} run(s) stopped early" for k, v in stopped.items() if v)
    main = main.drop(columns="parts")
    spread_file = params["claims"].get("kernel_spread")
    tol = {}
    if spread_file:
        from .reproducibility import read_claim_tolerances

        tol = read_claim_tolerances(spread_file, variant or params.get("variants", {}).get("default", "none"))
    main["margin_tolerance"] = [tol.get(int(c), np.nan) for c in main["claim"]]
    from .reproducibility import verdicts

    main["verdict"] = verdicts(main["margin"], main["pass"], main["margin_tolerance"])
    if notes:
        main.attrs["stopped"] = notes
    return main


def to_markdown(claims: pd.DataFrame, note: str = "") -> str:
    """One line per claim: verdict, the number, the threshold and the margin (rounded), the
    spread over seeds, and the reading at the report area; ``note`` (a law beyond the paper)
    is said under the title."""
    verdict = claims["verdict"] if "verdict" in claims else np.where(claims["pass"], "holds", "fails")
    n_hold, n_marginal = int((verdict == "holds").sum()), int((verdict == "marginal").sum())
    seeds = int(claims["seeds"].iloc[0]) if "seeds" in claims else 1
    head = f"{n_hold} of {len(claims)} hold" + (f", {n_marginal} marginal" if n_marginal else "")
    judged = (f"Judged on the mean of {seeds} seed(s) at the paper's A_T snapshot; the binding number is the "
              "test closest to failing, its seed spread is the standard deviation over seeds.")
    if n_marginal:
        judged += (" A claim is *marginal* when its margin lies within the cross-kernel tolerance of its "
                   "number (3x the spread measured across OpenBLAS kernel sets): another machine could "
                   "read it either way (docs/reproducibility.md).")
    lines = [f"# Claims of the paper, checked by simulation: {head}", ""]
    if note:
        lines += [f"**{note}**", ""]
    lines += [judged, ""]
    if claims.attrs.get("stopped"):
        lines += [f"Runs that stopped before the end of the A_T range: {claims.attrs['stopped']}.", ""]
    lines += ["| claim | verdict | binding test | number | threshold | margin | seed sd | seeds passing | at report area |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r, v in zip(claims.rename(columns={"pass": "passed"}).itertuples(index=False), verdict):
        verdict_text = {"holds": "holds", "fails": "does NOT hold", "marginal": f"marginal ({'holds' if r.passed else 'fails'} here)"}[v]
        rep = "holds" if r.pass_report_area else "does not hold"
        lines.append(f"| {r.claim} | **{verdict_text}** | {r.binding} {r.op} "
                     f"| {_fmt(r.value)} | {_fmt(r.threshold)} | {_fmt(r.margin, 2)} | {_fmt(r.value_sd, 2)} "
                     f"| {r.seeds_passing}/{seeds} | {rep} |")
    lines += [""]
    for r in claims.itertuples(index=False):
        lines.append(f"{r.claim}. {r.statement}. Measured: {r.measured} (test: {r.test}; paper: {r.paper})."
                     f"{(' ' + r.note) if r.note else ''}")
    return "\n".join(lines) + "\n"
