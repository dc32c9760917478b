"""Figures of the supplementary material that plot simulation output (curves, 3D fields).

Conventions as in :mod:`simulator.plots.main`: every function takes ``runs`` (grid name ->
list of RunData) and ``params`` and returns ``(figure, tidy DataFrame of the plotted
numbers)``. Curves against the tissue area A_T use the common grid of
``params["figures"]``; a run that ends before the end of that grid (stopped, or out of
steps) is not extrapolated and is named on the panel.
"""
from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.ticker import NullLocator
import numpy as np
import pandas as pd

from .. import analysis
from . import render
from .common import (AREA, AT, HEIGHT, LENGTH, RATE, REGION_COLOURS, REGION_NAMES, STRESS, TIME, colours, curves,
                     grid, plot_band, run_where, stopped_note)


# ----------------------------------------------------------------------------- helpers

def _end_area(r) -> float:
    return float(r.summary["area_total"].max())


def _short_note(ax, runs, params, name=lambda r: f"$\\eta$={r.eta:g}", y=0.98):
    """Name on the panel the runs that stopped, or that ran out of steps before the end
    of the A_T grid (their curves end early)."""
    stop = params["figures"]["area_stop"]
    bad = [r for r in runs if r.stopped_early or _end_area(r) < stop - 1e-9]
    if bad:
        txt = "; ".join(f"{name(r)} {'stopped' if r.stopped_early else 'ends'} at $A_T$={_end_area(r):.1f}"
                        for r in bad)
        ax.text(0.02, y, txt, transform=ax.transAxes, va="top", fontsize=5.5, color="0.4")


def _curves_by(runs, params, columns, key, names) -> pd.DataFrame:
    """:func:`curves` grouped by a tuple key, one column per key component (``names``)."""
    groups: dict = {}
    for r in runs:
        groups.setdefault(key(r), []).append(r)
    out = [curves(rs, params, columns, key=lambda r: 0).drop(columns="key").assign(**dict(zip(names, k)))
           for k, rs in sorted(groups.items())]
    return pd.concat(out, ignore_index=True)


def _rates_label(kf, ks) -> str:
    return f"$\\kappa_f$={kf:g}, $\\kappa_s$={ks:g}"


def _edges(polys):
    """Undirected walls -> the cells using them."""
    out: dict = {}
    for c, p in enumerate(polys):
        for a, b in zip(p, np.roll(p, -1)):
            out.setdefault((min(a, b), max(a, b)), []).append(c)
    return out


def _rim_cells(polys) -> np.ndarray:
    """Cells with a vertex on the outer (fixed) edge of the tissue."""
    rim_v = {v for e, cs in _edges(polys).items() if len(cs) == 1 for v in e}
    return np.array([any(int(v) in rim_v for v in p) for p in polys])


def _edge_neighbours(polys, cell) -> list[int]:
    """Cells sharing a wall (two vertices) with ``cell``."""
    out = set()
    for cs in _edges(polys).values():
        if cell in cs:
            out.update(cs)
    out.discard(cell)
    return sorted(out)


def _field3d(ax, X, polys, region, faces):
    """3D tissue with the given face colours, seen from the primordium's side; primordium
    cells edged green and boundary cells edged black."""
    C = _centroids(X, polys)
    p = C[region == 2].mean(axis=0) if (region == 2).any() else np.array([1.0, 0.0, 0.0])
    coll = render.tissue3d(ax, X, polys, faces, elev=35, azim=float(np.degrees(np.arctan2(p[1], p[0]))) - 35)
    edge = np.array([(0.25, 0.25, 0.25, 1.0)] * len(polys))
    lw = np.full(len(polys), 0.3)
    edge[region == 1] = (0.0, 0.0, 0.0, 1.0)
    lw[region == 1] = 0.6
    edge[region == 2] = plt.matplotlib.colors.to_rgba("#31a354")
    lw[region == 2] = 1.6
    coll.set_edgecolors(edge)
    coll.set_linewidths(lw)
    return coll


def _centroids(X, polys) -> np.ndarray:
    return np.array([X[p].mean(axis=0) for p in polys])


def _at(r, step):
    s = r.summary.set_index("step")
    return float(s.loc[step, "area_total"]), float(s.loc[step, "time"])


def _time_band(runs, column):
    """Replicate mean and sd of ``column`` against time (common time range)."""
    if len(runs) == 1:
        s = runs[0].summary
        return pd.DataFrame({"time": s["time"].to_numpy(), column: s[column].to_numpy(),
                             f"{column}_sd": 0.0, "replicates": 1})
    t_end = min(r.summary["time"].max() for r in runs)
    t = np.sort(np.unique(np.concatenate([r.summary["time"].to_numpy() for r in runs])))
    t = t[t <= t_end]
    ys = np.array([np.interp(t, r.summary["time"], r.summary[column]) for r in runs])
    return pd.DataFrame({"time": t, column: ys.mean(0), f"{column}_sd": ys.std(0, ddof=1),
                         "replicates": len(runs)})


# ----------------------------------------------------------------------------- S: exponential fits

def varyfkexponentialfit(runs, params):
    """Mean cell area against time, (a) primordium, (b) meristem, colour = kappa_f (one
    colour bar, however many kappa_f), with the fitted exponential A0 exp(kappa* t) of every
    run dashed. The fitted kappa* are in the data (and Table S2), not in a legend: a legend of
    one entry per kappa_f covered the curves at the paper's 20 values."""
    rs = runs["rg_sweep"]
    ks = params["grids"]["rg_sweep"]["kappa_s"]
    kfs = sorted({r.rates[0] for r in rs})
    cmap = plt.get_cmap("plasma")
    norm = plt.Normalize(min(kfs), max(kfs) if max(kfs) > min(kfs) else min(kfs) + 1)
    fig, axes = plt.subplots(1, 2, figsize=(7.4, 2.9))
    rows = []
    panels = [("mean_area_primordium", "primordium", "mean cell area $\\langle A_P\\rangle_c$ (" + AREA + ")",
               "(a) primordium cells"),
              ("mean_area_meristem", "meristem", "mean cell area $\\langle A_M\\rangle_c$ (" + AREA + ")",
               "(b) meristem cells")]
    for ax, (col, reg, yl, title) in zip(axes, panels):
        for kf in kfs:
            group = [r for r in rs if abs(r.rates[0] - kf) < 1e-12]
            c = cmap(norm(kf))
            band = _time_band(group, col)
            fitted = []
            for r in group:
                t = r.summary["time"].to_numpy()
                A = r.summary[col].to_numpy()
                A0, k = analysis.fit_exponential(t, A)
                fit = A0 * np.exp(k * t)
                ax.plot(t, fit, color="k", ls="--", lw=0.6, alpha=0.8, zorder=3)
                fitted.append(k)
                rows.append(pd.DataFrame({"region": reg, "kappa_f": kf, "kappa_s": r.rates[1], "seed": r.seed,
                                          "time": t, "mean_area": A, "fit": fit, "A0": A0, "kappa_star": k}))
            ax.plot(band["time"], band[col], color=c, lw=1.8)
            if len(group) > 1:
                ax.fill_between(band["time"], band[col] - band[f"{col}_sd"], band[col] + band[f"{col}_sd"],
                                color=c, alpha=0.2, lw=0)
        ax.set_xlabel(f"{TIME} $t$")
        ax.set_ylabel(yl)
        ax.set_title(title)
    from matplotlib.lines import Line2D

    fig.subplots_adjust(bottom=0.27, wspace=0.3)
    fig.legend(handles=[Line2D([], [], color=cmap(0.6), lw=1.8, label="simulation (seed mean; colour = $\\kappa_f$)"),
                        Line2D([], [], color="k", ls="--", lw=0.6, label="fitted $A_0 e^{\\kappa^* t}$, one per run "
                                                                       "($\\kappa^*$: data file, Table S2)")],
               loc="lower center", ncol=2, fontsize=7, bbox_to_anchor=(0.45, 0.0))
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes, label=f"$\\kappa_f$ ({RATE}; $\\kappa_s$ = {ks:g})")
    stopped_note(axes[0], rs)
    return fig, pd.concat(rows, ignore_index=True)


# ----------------------------------------------------------------------------- S: equal r_g

def growthRationChangeComparision(runs, params):
    """Height against A_T for two rate pairs with the same input ratio: (a) set rg9.6,
    (b) set rg4.8; the legend gives the input rates and each run's fitted r_g."""
    fig, axes = plt.subplots(1, 2, figsize=(7.2, 2.9), sharey=True)
    out = []
    for ax, name, t in zip(axes, ("equal_rg9.6", "equal_rg4.8"), "ab"):
        rs = runs[name]
        df = _curves_by(rs, params, ["height"], lambda r: r.rates, ("kappa_f", "kappa_s"))
        fits = {}
        for r in rs:
            fits.setdefault(r.rates, []).append(analysis.fitted_growth_ratio(r.summary)["r_g"])
        pairs = sorted(set(zip(df["kappa_f"], df["kappa_s"])))
        for (kf, ks), c, ls in zip(pairs, ["C0", "C3", "C2", "C1"], ["-", "--", ":", "-."]):
            rg = np.mean(fits[(kf, ks)])
            sub = df[(df["kappa_f"] == kf) & (df["kappa_s"] == ks)]
            plot_band(ax, sub, "height", color=c, ls=ls,
                      label=f"{_rates_label(kf, ks)} ($\\kappa_f/\\kappa_s$={kf / ks:.3g}); fitted $r_g$={rg:.2f}")
            out.append(sub.assign(set=name, r_g_fitted=rg,
                                                      r_g_fitted_sd=np.std(fits[(kf, ks)])))
        ax.set_xlabel(AT)
        ax.set_title(f"({t}) the paper's $r_g$ = {name.split('_rg')[1]} pair (set {name})", fontsize=8)
        ax.legend(fontsize=5.5, loc="upper left")
        _short_note(ax, rs, params, name=lambda r: _rates_label(*r.rates), y=0.75)
    axes[0].set_ylabel(HEIGHT)
    fig.tight_layout()
    return fig, pd.concat(out, ignore_index=True)


# ----------------------------------------------------------------------------- S: bending

def varyBending(runs, params):
    """Height against A_T for each bending stiffness mu_b, eta = 0 (solid) and
    eta = feedback_eta (dashed)."""
    rs = runs["bending"]
    fe = params["figures"]["feedback_eta"]
    df = _curves_by(rs, params, ["height"], lambda r: (float(r.scene["mechanics"]["mu_b"]), r.eta), ("mu_b", "eta"))
    mubs = sorted(df["mu_b"].unique())
    etas = sorted(df["eta"].unique())
    cols = {mb: f"C{i}" for i, mb in enumerate(mubs)}
    fig, ax = plt.subplots(figsize=(3.9, 3.1))
    for mb in mubs:
        for e in etas:
            sub = df[(df["mu_b"] == mb) & (df["eta"] == e)]
            if len(sub):
                plot_band(ax, sub, "height", color=cols[mb], ls="--" if e == fe else ("-" if e == 0 else ":"),
                          label=f"$\\mu_b$={mb:g}, $\\eta$={e:g}")
    ax.set_xlabel(AT)
    ax.set_ylabel(HEIGHT)
    ax.legend(fontsize=6, loc="lower right")
    _short_note(ax, rs, params, name=lambda r: f"$\\mu_b$={r.scene['mechanics']['mu_b']:g}, $\\eta$={r.eta:g}")
    kf, ks = rs[0].rates
    ax.set_title(f"{_rates_label(kf, ks)}", fontsize=8)
    return fig, df


# ----------------------------------------------------------------------------- S: roundness

def cellroundness(runs, params):
    """Roundness 2 sqrt(pi A)/C of primordium, boundary and meristem cells (region means)
    against eta: (a) at the largest A_T every run reaches (at most the end of the grid),
    (b) averaged over the A_T grid up to that area."""
    import seaborn as sns

    rs = runs["eta_rg4.8"]
    g = grid(params)
    a_star = min(float(g[-1]), min(_end_area(r) for r in rs))
    gg = np.r_[g[g < a_star], a_star]
    cols = [f"roundness_{REGION_NAMES[k]}" for k in (2, 1, 0)]
    rows = []
    for r in rs:
        d = analysis.on_area_grid(r.summary, gg, cols)
        for k in (2, 1, 0):
            c = f"roundness_{REGION_NAMES[k]}"
            base = {"eta": r.eta, "seed": r.seed, "kappa_f": r.rates[0], "kappa_s": r.rates[1],
                    "region": REGION_NAMES[k]}
            rows.append({**base, "measure": "at_area", "area_total": a_star, "roundness": float(d[c].iloc[-1])})
            rows.append({**base, "measure": "mean_over_growth", "area_total": np.nan,
                         "area_from": float(gg[0]), "area_to": a_star, "roundness": float(np.nanmean(d[c]))})
    data = pd.DataFrame(rows)
    fig, axes = plt.subplots(1, 2, figsize=(6.6, 2.9))
    palette = {REGION_NAMES[k]: REGION_COLOURS[k] for k in (2, 1, 0)}
    order = [REGION_NAMES[k] for k in (2, 1, 0)]
    kf, ks = rs[0].rates
    titles = (f"(a) at $A_T$ = {a_star:.1f}", f"(b) mean over $A_T$ = {gg[0]:.0f} to {a_star:.1f}")
    for ax, m, t in zip(axes, ("at_area", "mean_over_growth"), titles):
        sub = data[data["measure"] == m]
        sns.pointplot(data=sub, x="eta", y="roundness", hue="region", hue_order=order, palette=palette,
                      errorbar="sd", markers="o", linestyles="-", dodge=0.15, ax=ax, linewidth=1.2,
                      markersize=5, markeredgecolor="0.2", markeredgewidth=0.5)
        ax.set_xlabel("feedback $\\eta$ (dimensionless)")
        ax.set_ylabel("roundness $R = 2\\sqrt{\\pi A}/C$, region mean\n(dimensionless; 1 = disc)")
        ax.set_title(t)
        if ax.get_legend():
            ax.get_legend().remove()
    axes[0].legend(*axes[0].get_legend_handles_labels(), fontsize=6.5, title=_rates_label(kf, ks),
                   title_fontsize=6.5)
    lo = min(a.get_ylim()[0] for a in axes)
    hi = max(a.get_ylim()[1] for a in axes)
    for a in axes:
        a.set_ylim(lo, hi)
    _short_note(axes[1], rs, params, y=0.12)
    fig.tight_layout()
    return fig, data


# ----------------------------------------------------------------------------- S: Poisson ratio

def varyPoissonRatio(runs, params):
    """nu > 0 (lambda from the runs), for each eta against A_T: (a) boundary radial and
    orthoradial stress, (b) growth, (c) boundary area, (d) height."""
    rs = runs["poisson"]
    cols = ["boundary_stress_radial", "boundary_stress_orthoradial", "boundary_growth_radial",
            "boundary_growth_orthoradial", "area_boundary", "height"]
    df = curves(rs, params, cols)
    etas = sorted(df["key"].unique())
    cc = colours(len(etas))
    fig, axes = plt.subplots(2, 2, figsize=(6.8, 5.2))
    a, b, c, d = axes.ravel()
    for e, col in zip(etas, cc):
        sub = df[df["key"] == e]
        plot_band(a, sub, "boundary_stress_orthoradial", color=col, label=f"$\\eta$={e:g}")
        plot_band(a, sub, "boundary_stress_radial", color=col, ls="--")
        plot_band(b, sub, "boundary_growth_orthoradial", color=col)
        plot_band(b, sub, "boundary_growth_radial", color=col, ls="--")
        plot_band(c, sub, "area_boundary", color=col)
        plot_band(d, sub, "height", color=col, label=f"$\\eta$={e:g}")
    a.axhline(0, color="0.6", lw=0.6)
    a.set_ylabel("$\\langle\\sigma\\rangle_c$ (solid: $\\sigma_o$, dashed: $\\sigma_r$)\n" + f"({STRESS})")
    b.set_ylabel("$\\langle g\\rangle_c$ (solid: $g_o$, dashed: $g_r$)\n" + f"({RATE})")
    c.set_ylabel(f"boundary area ({AREA})")
    d.set_ylabel(HEIGHT)
    for ax, t in zip(axes.ravel(), "abcd"):
        ax.set_xlabel(AT)
        ax.set_title(f"({t})")
    a.legend(fontsize=6)
    lam = float(rs[0].scene["mechanics"]["lam"])
    mu = float(rs[0].scene["mechanics"].get("mu", 1.0))
    nu = lam / (2 * mu + lam)        # inverse of lam = 2 mu nu / (1 - nu)
    kf, ks = rs[0].rates
    fig.suptitle(f"$\\nu$ = {nu:.3g} ($\\lambda$ = {lam:.3g}, $\\mu$ = {mu:g}), {_rates_label(kf, ks)}", fontsize=8)
    _short_note(c, rs, params)
    fig.tight_layout()
    return fig, df.rename(columns={"key": "eta"}).assign(lam=lam, nu=nu)


# ----------------------------------------------------------------------------- primordium vs control

def primiordia_nonprimiordia_ChangeComparision(runs, params):
    """(a) top-down view of the initial dome: primordium (green) and the control patch
    (magenta: cell nearest the primordium top mirrored through the summit, plus its
    neighbours); (b) height of both against A_T (eta = 0)."""
    kf, ks = params["grids"]["eta_sweep"]["rates"]["rg4.8"]
    rs = run_where(runs["eta_rg4.8"], kappa_f=kf, kappa_s=ks, eta=0.0)
    r = rs[0]
    X, polys, region = r.mesh(0)
    C = _centroids(X, polys)
    prim = np.nonzero(region == 2)[0]
    top = int(prim[np.argmin(np.linalg.norm(C[prim, :2] - C[prim, :2].mean(0), axis=1))])
    mirror = -C[top, :2]
    ctrl = int(np.argmin(np.linalg.norm(C[:, :2] - mirror, axis=1)))
    patch = [ctrl] + _edge_neighbours(polys, ctrl)
    face = np.full((len(polys), 4), (0.92, 0.92, 0.92, 1.0))
    face[region == 2] = plt.matplotlib.colors.to_rgba("#31a354")
    face[patch] = plt.matplotlib.colors.to_rgba("#dd3497")
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.0), gridspec_kw={"width_ratios": [1, 1.25]})
    render.topdown(axes[0], X, polys, face, title="(a) initial dome, top-down")
    axes[0].plot(*C[top, :2], "k+", ms=6)
    axes[0].plot(*C[ctrl, :2], "kx", ms=5)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    axes[0].legend(handles=[Patch(facecolor="#31a354", edgecolor="0.3", label="primordium"),
                            Patch(facecolor="#dd3497", edgecolor="0.3", label="non-primordial patch"),
                            Line2D([], [], color="k", marker="+", ls="none", label="top cell"),
                            Line2D([], [], color="k", marker="x", ls="none", ms=4, label="its mirror $(-x,-y)$")],
                   loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, fontsize=6)
    df = curves(rs, params, ["height", "height_control"], key=lambda q: q.eta)
    plot_band(axes[1], df, "height", color="#31a354", label="primordium $h$")
    plot_band(axes[1], df, "height_control", color="#dd3497", ls="--", label="non-primordial patch $h$")
    axes[1].set_xlabel(AT)
    axes[1].set_ylabel(HEIGHT)
    axes[1].set_title(f"(b) {_rates_label(kf, ks)}, $\\eta$ = 0")
    axes[1].legend(fontsize=6.5)
    _short_note(axes[1], rs, params, y=0.8)
    fig.tight_layout()
    shape = pd.DataFrame({"panel": "a", "cell": np.arange(len(polys)), "region": region,
                          "patch": np.where(region == 2, "primordium", "other"),
                          "centroid_x": C[:, 0], "centroid_y": C[:, 1]})
    shape.loc[patch, "patch"] = "control"
    shape["marker"] = ""
    shape.loc[top, "marker"] = "top"
    shape.loc[ctrl, "marker"] = "control_centre"
    curve = df.drop(columns="key").assign(panel="b", eta=0.0)
    return fig, pd.concat([shape, curve], ignore_index=True)


# ----------------------------------------------------------------------------- Gaussian curvature

def _cells_rim(r):
    X, polys, region = r.mesh(0)
    return _rim_cells(polys)


def gaussiancurvature(runs, params):
    """(a), (b) Gaussian curvature per cell at the final A_T for eta = 0 and feedback_eta
    (cells on the fixed rim greyed: their curvature is the rim artefact); (c) mean over the
    boundary cells off the rim against A_T for each eta."""
    f = params["figures"]
    rs = runs["eta_rg4.8"]
    kf, ks = params["grids"]["eta_sweep"]["rates"]["rg4.8"]
    e0 = run_where(rs, kappa_f=kf, kappa_s=ks, eta=0.0)[0]
    e8 = run_where(rs, kappa_f=kf, kappa_s=ks, eta=f["feedback_eta"])[0]
    shown = []
    for r in (e0, e8):
        step = r.step_at_area(f["area_stop"])
        X, polys, region = r.mesh(step)
        rim = _rim_cells(polys)
        K = r.cells_at(step).set_index("cell")["gaussian_curvature"].reindex(range(len(polys))).to_numpy()
        shown.append((r, step, X, polys, region, rim, K))
    allK = np.concatenate([np.where(s[5], np.nan, s[6]) for s in shown])
    m = float(np.nanmax(np.abs(allK)))
    fig = plt.figure(figsize=(11.5, 4.4))
    gs = fig.add_gridspec(1, 3, width_ratios=[1.35, 1.35, 1])
    rows = []
    sm = None
    for i, (r, step, X, polys, region, rim, K) in enumerate(shown):
        ax = fig.add_subplot(gs[0, i], projection="3d")
        faces, sm = render.field_colours(np.where(rim, np.nan, K), cmap="RdBu_r", vmin=-m, vmax=m)
        _field3d(ax, X, polys, region, faces)
        A, _ = _at(r, step)
        ax.set_title(f"({'ab'[i]}) $\\eta$ = {r.eta:g}, $A_T$ = {A:.1f}")
        rows.append(pd.DataFrame({"panel": "ab"[i], "eta": r.eta, "step": step, "area_total": A,
                                  "cell": np.arange(len(polys)), "region": region, "rim": rim,
                                  "gaussian_curvature": K}))
    cb = fig.colorbar(sm, ax=fig.axes[:2], shrink=0.6, pad=0.02, location="bottom")
    cb.set_label(f"Gaussian curvature $K$ (1/{LENGTH}$^2$; grey faces: cells on the fixed rim; edges: primordium "
                 "green, boundary black)", fontsize=7)
    ax = fig.add_subplot(gs[0, 2])
    g = grid(params)
    etas = sorted({r.eta for r in rs})
    cc = dict(zip(etas, colours(len(etas))))
    frames = {}
    for r in rs:
        rim = _cells_rim(r)
        c = r.cells
        b = c[(c["region"] == 1) & ~rim[c["cell"].to_numpy()]].groupby("step")["gaussian_curvature"].mean()
        s = r.summary.set_index("step").join(b.rename("K_boundary_off_rim")).reset_index()
        frames.setdefault(r.eta, []).append(analysis.on_area_grid(s, g, ["K_boundary_off_rim"]))
    out = []
    for e in etas:
        band = analysis.replicate_band(frames[e])
        band["replicates"] = len(frames[e])
        plot_band(ax, band, "K_boundary_off_rim", color=cc[e], label=f"$\\eta$={e:g}")
        out.append(band.assign(panel="c", eta=e))
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel(AT)
    ax.set_ylabel("$\\langle K\\rangle_c$, boundary cells off the rim\n" + f"(1/{LENGTH}$^2$)")
    ax.set_title("(c)")
    ax.legend(fontsize=6.5)
    _short_note(ax, rs, params, y=0.12)
    fig.subplots_adjust(left=0.02, right=0.98, wspace=0.35, bottom=0.3)
    return fig, pd.concat(rows + out, ignore_index=True)


# ----------------------------------------------------------------------------- stiffness modulation

def _stiffness_means(r):
    """Per-cell mean over all recorded steps of E~ orthoradial and radial."""
    return r.cells.groupby("cell")[["stiffness_orthoradial", "stiffness_radial"]].mean()


def _stiffness_figure(runs, params, eta):
    """E~ orthoradial and radial, per-cell mean over every recorded step, on the last
    recorded shape of the run with ``eta``. One colour scale for eta = 0 and feedback_eta:
    +-max |E~| over the cells off the fixed rim of both runs (rim cells, whose E~ is set by
    the clamped base, saturate beyond it)."""
    rs = runs["eta_rg4.8"]
    f = params["figures"]
    kf, ks = params["grids"]["eta_sweep"]["rates"]["rg4.8"]
    both = [run_where(rs, kappa_f=kf, kappa_s=ks, eta=e)[0] for e in (0.0, f["feedback_eta"])]
    lims, rims = [], {}
    for q in both:
        rims[id(q)] = _cells_rim(q)
        v = _stiffness_means(q).reindex(range(len(rims[id(q)])))
        v = v[~rims[id(q)]].to_numpy()
        lims.append(float(np.nanmax(np.abs(v))) if np.isfinite(v).any() else 0.0)
    m = max(lims)
    m = m if m > 0 else 1.0
    r = run_where(rs, kappa_f=kf, kappa_s=ks, eta=eta)[0]
    other = [q for q in both if q is not r][0]
    step = int(r.shape_steps[-1])
    X, polys, region = r.mesh(step)
    rim = rims[id(r)]
    E = _stiffness_means(r).reindex(range(len(polys)))
    A, _ = _at(r, step)
    fig = plt.figure(figsize=(9.0, 4.4))
    rows = []
    for i, (col, sym, name) in enumerate((("stiffness_orthoradial", "o", "orthoradial"),
                                          ("stiffness_radial", "r", "radial"))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        v = E[col].to_numpy()
        faces, sm = render.field_colours(v, cmap="RdBu_r", vmin=-m, vmax=m)
        _field3d(ax, X, polys, region, faces)
        b = v[(region == 1) & ~rim]
        ax.set_title(f"({'ab'[i]}) {name} $\\tilde E_{sym}$\n"
                     f"off-rim boundary cells: mean {np.nanmean(b):+.2f}, range [{np.nanmin(b):+.2f}, {np.nanmax(b):+.2f}]",
                     fontsize=7)
        if np.isfinite(v).any() and np.nanmax(np.abs(v)) == 0:
            ax.text2D(0.5, 0.92, f"$\\tilde E_{sym}$ = 0 in every cell", transform=ax.transAxes, ha="center",
                      fontsize=7, color="0.3")
        cb = fig.colorbar(sm, ax=ax, shrink=0.55, pad=0.06, location="bottom", extend="both")
        cb.set_label(f"$\\langle\\tilde E_{sym}\\rangle$, mean over all steps (dimensionless)")
        rows.append(pd.DataFrame({"panel": "ab"[i], "direction": name, "eta": r.eta,
                                  "kappa_f": kf, "kappa_s": ks, "mesh_step": step, "area_total": A,
                                  "steps_averaged": int(r.cells["step"].nunique()), "colour_limit": m,
                                  "cell": np.arange(len(polys)), "region": region, "rim": rim,
                                  "E_tilde_mean": v}))
    fig.text(0.5, 0.01, f"{_rates_label(kf, ks)}, $\\eta$ = {r.eta:g}; last recorded shape, $A_T$ = {A:.1f}. "
             f"Colour scale shared with $\\eta$ = {other.eta:g}, set by the cells off the fixed rim (rim cells "
             f"saturate).\nGrey: undefined (top cell). Edges: primordium green, boundary black.",
             ha="center", va="top", fontsize=6.5)
    stopped_note(fig.axes[0], [r])
    return fig, pd.concat(rows, ignore_index=True)


def stiffnessReorganisationn8(runs, params):
    """E~ orthoradial and radial per cell, averaged over growth, eta = feedback_eta."""
    return _stiffness_figure(runs, params, params["figures"]["feedback_eta"])


def stiffnessReorganisationn0(runs, params):
    """The same for eta = 0."""
    return _stiffness_figure(runs, params, 0.0)


# ----------------------------------------------------------------------------- verification

def work_precision_figure(d: pd.DataFrame):
    """Log-log error against relaxation wall time, per knob, for h, A_p and r_g."""
    fig, axes = plt.subplots(1, 3, figsize=(9, 3.0))
    styles = {"dt_euler": ("o-", "Euler, dt"), "dt_heun": ("s-", "Heun, dt"),
              "gtol_euler": ("^--", "Euler dt=1, gtol"), "gtol_heun": ("v--", "Heun (default), gtol")}
    for ax, q, lab in zip(axes, ["height", "area_primordium", "r_g"], ["$h$", "$A_p$", "$r_g$"]):
        for knob, (st, name) in styles.items():
            s = d[(d["knob"] == knob) & (d[f"{q}_error"] > 0)]
            if knob.startswith("gtol") and len(s):
                # the series ends at its own stepping relaxed at the tight tolerance
                tight = d[d["knob"].isin(["dt_euler", "dt_heun"]) & (d["integrator"] == s["integrator"].iloc[0])
                          & np.isclose(d["dt"], s["dt"].iloc[0])]
                s = pd.concat([s, tight])
            s = s.sort_values("seconds")
            if len(s):
                ax.loglog(s["seconds"], s[f"{q}_error"], st, ms=4, label=name)
                for _, r in s.iterrows():
                    txt = f"{r['gtol']:.0e}" if knob.startswith("gtol") else f"{r['dt']:g}"
                    ax.annotate(txt, (r["seconds"], r[f"{q}_error"]), fontsize=5, xytext=(2, 2),
                                textcoords="offset points")
        ax.set_xlabel("relaxation wall time (s)")
        ax.set_ylabel(f"relative error of {lab} at the area target\n(dimensionless)")
        ax.axhline(0.01, color="0.6", lw=0.6, ls=":")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    return fig


def stability_figure(d: pd.DataFrame):
    """Outcome per case: steps reached (bar), coloured by outcome, worst residual annotated."""
    fig, ax = plt.subplots(figsize=(6, 0.3 * len(d) + 1.0))
    col = {"complete": "#1a9850", "stopped": "#d73027", "failed": "#762a83"}
    y = np.arange(len(d))
    ax.barh(y, d["steps"], color=[col.get(o, "0.5") for o in d["outcome"]])
    for yi, (_, r) in zip(y, d.iterrows()):
        ax.text(r["steps"], yi, f"  {r['outcome']}, A_T x{r['area_ratio']:.2f}, max force {r['worst_residual']:.1e}",
                va="center", fontsize=6)
    ax.set_yticks(y, d["case"])
    ax.set_xlabel("growth steps reached")
    ax.set_xlim(0, d["steps"].max() * 1.9 + 1)
    ax.invert_yaxis()
    return fig


def paper_size_figure(d: pd.DataFrame):
    """h at each tissue area against dt at L = 10, Euler and Heun, with both extrapolations."""
    areas = sorted(d["area_total"].unique())
    fig, axes = plt.subplots(1, len(areas), figsize=(3.2 * len(areas), 2.8), squeeze=False)
    for ax, a in zip(axes[0], areas):
        s = d[d["area_total"] == a]
        for integrator, st in (("euler", "o-"), ("heun", "s-")):
            r = s[s["integrator"] == integrator].sort_values("dt")
            ax.semilogx(r["dt"], r["height"], st, ms=4, label=integrator.capitalize())
            ax.axhline(float(r[f"height_ref_{integrator}"].iloc[0]), lw=0.7, ls="--",
                       color=ax.lines[-1].get_color(), label=f"{integrator.capitalize()} extrapolation")
        dts = sorted(s["dt"].unique())
        ax.set_xticks(dts, [f"{v:g}" for v in dts])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xlabel(f"time step dt ({TIME})")
        ax.set_ylabel(f"$h$ at $A_T$ = {a:g} ({LENGTH})")
        ax.set_title(f"L = 10, $A_T$ = {a:g}", fontsize=8)
    axes[0][0].legend(fontsize=6)
    fig.tight_layout()
    return fig
