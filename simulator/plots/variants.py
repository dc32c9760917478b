"""Figures of ours for the variant study: locking against A_T, and fig:feedbackGrowth under
the default exemption and under the authors' public driver (feedback in every cell)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from .. import analysis

from .common import colours, curves, plot_band, stopped_note
from .main import _eta_panels

LOCKED = [("locked_base", "cells touching the fixed base"), ("locked_meristem", "meristem"),
          ("locked_boundary", "boundary"), ("locked_primordium", "primordium")]


def lockedFraction(runs, params):
    """Fraction of locked cells (no rest-shape growth in either direction) against A_T, per
    region, for each eta of the r_g 4.8 sweep (seed mean and +-1 sd band)."""
    cols = [c for c, _ in LOCKED]
    df = curves(runs["eta_rg4.8"], params, cols)
    etas = sorted(df["key"].unique())
    fig, axes = plt.subplots(1, len(LOCKED), figsize=(10, 2.8), sharey=True)
    for ax, (col, title), tag in zip(axes, LOCKED, "abcd"):
        for e, c in zip(etas, colours(len(etas))):
            plot_band(ax, df[df["key"] == e], col, label=f"$\\eta$ = {e:g}", color=c)
        ax.set_title(f"({tag}) {title}", fontsize=8)
        ax.set_xlabel("tissue area $A_T$ (cell sides$^2$)")
    axes[0].set_ylabel("locked fraction of cells")
    axes[0].set_ylim(-0.02, 1.02)
    axes[-1].legend(fontsize=6)
    stopped_note(axes[0], runs["eta_rg4.8"])
    fig.tight_layout()
    return fig, df.rename(columns={"key": "eta"})


def feedbackGrowthVariants(runs, params):
    """fig:feedbackGrowth (primordial area and height against A_T for the eta sweep at r_g
    4.8) under the default feedback exemption (top) and under the other exemption variant
    (bottom; ``params["other_variant"]``, runs ``eta_other``)."""
    fig, axes = plt.subplots(2, 2, figsize=(7, 5.4), sharey="col")
    out = []
    other = params["other_variant"]
    labels = {"eta_rg4.8": f"default ({params['variants']['default']})", "eta_other": f"other exemption ({other})"}
    for row, name in enumerate(("eta_rg4.8", "eta_other")):
        df = _eta_panels(axes[row], runs[name], params, ["area_primordium", "height"],
                         ["primordial area $A_p$ (cell sides$^2$)", "height $h$ (cell sides)"])
        seeds = int(df["replicates"].max())
        axes[row, 0].set_title(f"({'ac'[row]}) {labels[name]}, {seeds} seed(s)", fontsize=8)
        axes[row, 1].set_title(f"({'bd'[row]})", fontsize=8)
        out.append(df.assign(set=name, variant=params["variants"]["default"] if row == 0 else other))
    axes[0, 1].legend(fontsize=6)
    fig.tight_layout()
    return fig, pd.concat(out, ignore_index=True)


def _at_snapshot(runs, area, key):
    """Seed mean and sd of (A_p, h) at A_T ``area``, one row per ``key(run)``."""
    rows = [dict(key=key(r), seed=r.seed, area_primordium=analysis.value_at_area(r.summary, "area_primordium", area),
                 height=analysis.value_at_area(r.summary, "height", area)) for r in runs]
    df = pd.DataFrame(rows)
    g = df.groupby("key")[["area_primordium", "height"]]
    out = g.mean().join(g.std(ddof=1).fillna(0.0), rsuffix="_sd").join(g.size().rename("replicates"))
    return out.reset_index()


def heightAtEqualArea(runs, params):
    """Height against primordial area at the snapshot A_T. (a) The default's eta = 0
    growth-ratio sweep (how much height faster growth alone makes at each A_p) and the eta
    sweep at r_g 4.8 under every variant. (b) The excess of each run's h over the h of its
    own variant's eta = 0 sweep at the same A_p (analysis.height_at_equal_area)."""
    area = float(params["figures"]["area_stop"])
    default = params["variants"]["default"]
    variants = [k[len("eta_"):] for k in runs if k.startswith("eta_")]
    palette = [c for i, c in enumerate(plt.get_cmap("tab10").colors) if i != 7]   # grey is the reference's
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(8, 3.3))
    out = []
    for v, c in zip(variants, palette * 2):
        ref = _at_snapshot(runs[f"rg_{v}"], area, lambda r: r.rates[0]).rename(columns={"key": "kappa_f"})
        out.append(ref.assign(set=f"rg_{v}", variant=v, eta=0.0))
        if v == default:
            ax.errorbar(ref["area_primordium"], ref["height"], xerr=ref["area_primordium_sd"], yerr=ref["height_sd"],
                        color="0.5", marker="s", ms=3, lw=1, label=f"$\\eta$ = 0, $\\kappa_f$ swept ({v})")
        pts = _at_snapshot(runs[f"eta_{v}"], area, lambda r: r.eta).rename(columns={"key": "eta"})
        pts["reference_height"], pts["height_excess"] = analysis.height_at_equal_area(
            pts["area_primordium"], pts["height"], ref["area_primordium"], ref["height"])
        ax.errorbar(pts["area_primordium"], pts["height"], xerr=pts["area_primordium_sd"], yerr=pts["height_sd"],
                    color=c, marker="o", ms=3, lw=1, label=v)
        for e, a, h in zip(pts["eta"], pts["area_primordium"], pts["height"]):
            if e > 0:
                ax.annotate(f"{e:g}", (a, h), fontsize=5, color=c, xytext=(2, 2), textcoords="offset points")
        bx.plot(pts["eta"], pts["height_excess"], marker="o", ms=3, color=c, label=v)
        out.append(pts.assign(set=f"eta_{v}", variant=v))
    ax.set_xlabel(f"primordial area $A_p$ at $A_T$ = {area:g} (cell sides$^2$)")
    ax.set_ylabel("height $h$ (cell sides)")
    ax.set_title("(a) height against primordial area (labels: $\\eta$)", fontsize=8)
    ax.legend(fontsize=6)
    bx.axhline(0.0, color="0.5", lw=0.8)
    bx.set_xscale("symlog", linthresh=1.0)
    bx.set_xlabel("feedback $\\eta$")
    bx.set_ylabel("$h$ / $h_{\\eta=0}$(same $A_p$) - 1")
    bx.set_title("(b) height beyond faster growth alone (own variant's $\\eta$ = 0 sweep)", fontsize=8)
    fig.tight_layout()
    return fig, pd.concat(out, ignore_index=True)
