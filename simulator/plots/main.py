"""Figures of the main text."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .. import analysis
from . import render
from .common import AP, AT, HEIGHT, LENGTH, RATE, STRESS, colours, curves, plot_band, run_where, stopped_note


def _eta_panels(ax_list, runs, params, columns, ylabels, title_suffix=""):
    df = curves(runs, params, columns)
    etas = sorted(df["key"].unique())
    cols = colours(len(etas))
    for ax, col, yl in zip(ax_list, columns, ylabels):
        for e, c in zip(etas, cols):
            plot_band(ax, df[df["key"] == e], col, label=f"$\\eta$ = {e:g}", color=c)
        ax.set_xlabel(AT)
        ax.set_ylabel(yl)
    stopped_note(ax_list[0], runs)
    return df.rename(columns={"key": "eta"})


def feedbackGrowth(runs, params):
    """(a) primordial area and (b) height against A_T for the eta sweep at r_g 4.8 (top)
    and the check at r_g 9.4 (bottom)."""
    fig, axes = plt.subplots(2, 2, figsize=(7, 5.4))
    out = []
    for row, name in enumerate(("eta_rg4.8", "eta_rg9.4")):
        kf, ks = params["grids"]["eta_sweep"]["rates"][name.split("_")[1]]
        df = _eta_panels(axes[row], runs[name], params, ["area_primordium", "height"],
                         [AP, HEIGHT])
        axes[row, 0].set_title(f"({'ac'[row]}) $\\kappa_f$={kf:g}, $\\kappa_s$={ks:g}")
        axes[row, 1].set_title(f"({'bd'[row]})")
        out.append(df.assign(set=name))
    axes[0, 1].legend()
    fig.tight_layout()
    return fig, pd.concat(out, ignore_index=True)


def growthRatioChange(runs, params):
    """(a) primordial area and (b) height against A_T for the kappa_f sweep (eta = 0)."""
    fig, axes = plt.subplots(1, 2, figsize=(7, 2.9))
    df = curves(runs["rg_sweep"], params, ["area_primordium", "height"], key=lambda r: r.rates[0])
    kfs = sorted(df["key"].unique())
    cmap = plt.get_cmap("plasma")
    norm = plt.Normalize(min(kfs), max(kfs))
    for k in kfs:
        sub = df[df["key"] == k]
        for ax, col in zip(axes, ["area_primordium", "height"]):
            plot_band(ax, sub, col, color=cmap(norm(k)))
    for ax, yl, t in zip(axes, [AP, HEIGHT], ["(a)", "(b)"]):
        ax.set_xlabel(AT)
        ax.set_ylabel(yl)
        ax.set_title(t)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes, label=f"$\\kappa_f$ ({RATE}; $\\kappa_s$ = {params['grids']['rg_sweep']['kappa_s']:g})")
    stopped_note(axes[0], runs["rg_sweep"])
    return fig, df.rename(columns={"key": "kappa_f"})


def feedbackROStress(runs, params):
    """Boundary cells against A_T for each eta: (a) radial and orthoradial stress,
    (b) radial and orthoradial growth, (c) total boundary area."""
    fig, axes = plt.subplots(1, 3, figsize=(9, 2.9))
    cols = ["boundary_stress_radial", "boundary_stress_orthoradial", "boundary_growth_radial",
            "boundary_growth_orthoradial", "area_boundary"]
    df = curves(runs["eta_rg4.8"], params, cols)
    etas = sorted(df["key"].unique())
    cc = colours(len(etas))
    for e, c in zip(etas, cc):
        sub = df[df["key"] == e]
        plot_band(axes[0], sub, "boundary_stress_orthoradial", color=c, label=f"$\\eta$={e:g}")
        plot_band(axes[0], sub, "boundary_stress_radial", color=c, ls="--")
        plot_band(axes[1], sub, "boundary_growth_orthoradial", color=c)
        plot_band(axes[1], sub, "boundary_growth_radial", color=c, ls="--")
        plot_band(axes[2], sub, "area_boundary", color=c)
    axes[0].axhline(0, color="0.6", lw=0.6)
    axes[0].set_ylabel("$\\langle\\sigma\\rangle_c$ (solid: $\\sigma_o$, dashed: $\\sigma_r$)\n" + f"({STRESS})")
    axes[1].set_ylabel("$\\langle g\\rangle_c$ (solid: $g_o$, dashed: $g_r$)\n" + f"({RATE})")
    axes[2].set_ylabel("boundary area (cell sides$^2$)")
    for ax, t in zip(axes, "abc"):
        ax.set_xlabel(AT)
        ax.set_title(f"({t})")
    axes[0].legend(fontsize=6)
    stopped_note(axes[2], runs["eta_rg4.8"])
    fig.tight_layout()
    return fig, df.rename(columns={"key": "eta"})


def anisotropy_points(runs, params) -> pd.DataFrame:
    """Per run: height growth rate dh/dA_T and mean boundary stress anisotropy over the
    common A_T range."""
    g = np.linspace(params["figures"]["area_start"], params["figures"]["area_stop"], params["figures"]["area_points"])
    rows = []
    for r in runs:
        d = analysis.on_area_grid(r.summary, g, ["height", "boundary_stress_anisotropy"])
        rows.append({"eta": r.eta, "seed": r.scene["seed"], "kappa_f": r.rates[0], "kappa_s": r.rates[1],
                     "dh_dA": analysis.slope(d["area_total"], d["height"]),
                     "stress_anisotropy": float(np.nanmean(d["boundary_stress_anisotropy"])),
                     "stopped_early": r.stopped_early})
    return pd.DataFrame(rows)


def anisotropyScatterPlot(runs, params):
    """Height growth rate dh/dA_T against boundary stress anisotropy, one point per eta."""
    fig, ax = plt.subplots(figsize=(3.6, 3.0))
    out = []
    for name, marker in (("eta_rg4.8", "o"), ("eta_rg9.4", "s")):
        d = anisotropy_points(runs[name], params)
        m = d.groupby("eta").agg(dh_dA=("dh_dA", "mean"), dh_sd=("dh_dA", "std"),
                                 an=("stress_anisotropy", "mean"), an_sd=("stress_anisotropy", "std")).reset_index()
        sc = ax.scatter(m["an"], m["dh_dA"], c=m["eta"], cmap="viridis", marker=marker, s=28,
                        label=name.replace("eta_rg", "$r_g$ ") + " (input)", edgecolors="k", linewidths=0.4)
        if len(params["seeds"]) > 1:
            ax.errorbar(m["an"], m["dh_dA"], xerr=m["an_sd"], yerr=m["dh_sd"], fmt="none", ecolor="0.5", lw=0.6)
        out.append(d.assign(set=name))
    fig.colorbar(sc, ax=ax, label="feedback $\\eta$ (dimensionless)")
    ax.set_xlabel("boundary stress anisotropy $\\langle\\sigma_1-\\sigma_2\\rangle$\n" + f"({STRESS})")
    ax.set_ylabel(f"height growth rate $dh/dA_T$ (1/{LENGTH})")
    ax.legend(fontsize=6)
    return fig, pd.concat(out, ignore_index=True)


def _final_shape(ax, run, area, colour_by="region"):
    step = run.step_at_area(area)
    X, polys, region = run.mesh(step)
    render.tissue3d(ax, X, polys, render.region_colours(region))
    return step, X


def lockhartHomogeneousGrowth(runs, params):
    """(a) initial dome; shapes at the final A_T: (b) uniform kappa, (c) r_g 4.8 eta 0,
    (d) r_g 4.8 eta = feedback_eta."""
    f = params["figures"]
    kf, ks = params["grids"]["eta_sweep"]["rates"]["rg4.8"]
    e0 = run_where(runs["eta_rg4.8"], kappa_f=kf, kappa_s=ks, eta=0.0)[0]
    e8 = run_where(runs["eta_rg4.8"], kappa_f=kf, kappa_s=ks, eta=f["feedback_eta"])[0]
    uni = runs["uniform"][0]
    fig = plt.figure(figsize=(11, 3.6))
    rows = []
    panels = [("(a) initial", e0, None), ("(b) uniform $\\kappa$", uni, f["area_stop"]),
              ("(c) $\\eta$ = 0", e0, f["area_stop"]), (f"(d) $\\eta$ = {f['feedback_eta']:g}", e8, f["area_stop"])]
    for i, (title, run, area) in enumerate(panels):
        ax = fig.add_subplot(1, 4, i + 1, projection="3d")
        step = 0 if area is None else run.step_at_area(area)
        X, polys, region = run.mesh(step)
        render.tissue3d(ax, X, polys, render.region_colours(region))
        A = float(run.summary.set_index("step").loc[step, "area_total"])
        h = float(run.summary.set_index("step").loc[step, "height"])
        ax.set_title(f"{title}\n$A_T$={A:.0f} cell sides$^2$, h={h:.2f} cell sides", fontsize=8)
        rows.append({"panel": title, "step": step, "area_total": A, "height": h, "eta": run.eta,
                     "kappa_f": run.rates[0], "kappa_s": run.rates[1]})
    # room between the panels: a 3D axes' z label sits right of its box, under the next panel
    fig.subplots_adjust(left=0.01, right=0.95, wspace=0.32)
    return fig, pd.DataFrame(rows)
