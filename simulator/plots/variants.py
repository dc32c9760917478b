"""Figures of ours for the variant study: locking against A_T, and fig:feedbackGrowth under
the default exemption and under the authors' public driver (feedback in every cell)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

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
    4.8) under the default feedback exemption (top) and with feedback in every cell (bottom)."""
    fig, axes = plt.subplots(2, 2, figsize=(7, 5.4), sharey="col")
    out = []
    labels = {"eta_rg4.8": f"default ({params['variants']['default']})", "eta_none": "feedback in every cell (none)"}
    for row, name in enumerate(("eta_rg4.8", "eta_none")):
        df = _eta_panels(axes[row], runs[name], params, ["area_primordium", "height"],
                         ["primordial area $A_p$ (cell sides$^2$)", "height $h$ (cell sides)"])
        seeds = int(df["replicates"].max())
        axes[row, 0].set_title(f"({'ac'[row]}) {labels[name]}, {seeds} seed(s)", fontsize=8)
        axes[row, 1].set_title(f"({'bd'[row]})", fontsize=8)
        out.append(df.assign(set=name))
    axes[0, 1].legend(fontsize=6)
    fig.tight_layout()
    return fig, pd.concat(out, ignore_index=True)
