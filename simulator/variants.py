"""The model-variant study: one claims table per variant, gathered into a claims matrix.

A variant is a set of scene keys the paper leaves open (config ``variants.study``). The
matrix has one row per (claim, variant) with the verdict, the binding number, its
threshold and margin, and per variant how its runs ended and how much of the tissue locked.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from . import analysis
from .layout import run_label


def run_table(runs, areas=(850.0, 800.0)) -> pd.DataFrame:
    """One row per run: parameters, status, end point and time, fitted r_g, height and
    primordial area at the given tissue areas, and the locked fractions at the end.

    Parameters
    ----------
    runs : list of RunData
    areas : tuple of float
        Tissue areas A_T at which ``height_<A>`` and ``area_primordium_<A>`` are read
        (NaN if the run ended before).
    """
    rows = []
    for r in runs:
        s = r.summary
        fit = analysis.fitted_growth_ratio(s) if len(s) > 2 else {"r_g": np.nan}
        last = s.iloc[-1]
        at = {f"{c}_{a:g}": analysis.value_at_area(s, c, a) for a in areas for c in ("height", "area_primordium")}
        rows.append({"run": run_label(r.folder), "eta": r.eta, "kappa_f": r.rates[0], "kappa_s": r.rates[1],
                     "mu_b": float(r.scene["mechanics"]["mu_b"]), "lam": float(r.scene["mechanics"]["lam"]),
                     "division": bool(r.scene["division"]["enabled"]), "seed": int(r.scene["seed"]),
                     "status": r.status.get("status", "?"), "message": r.status.get("message", ""),
                     "steps": int(last["step"]), "time": float(last["time"]),
                     "final_area_total": float(last["area_total"]), "r_g": float(fit["r_g"]), **at,
                     **{c: float(last[c]) for c in s.columns if c.startswith("locked_")}})
    return pd.DataFrame(rows).drop_duplicates("run").reset_index(drop=True)


def claims_matrix(claims: dict[str, pd.DataFrame], runs: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Long table claim x variant.

    Parameters
    ----------
    claims : dict variant -> claims table (:func:`simulator.claims.evaluate`)
    runs : dict variant -> run table (:func:`run_table`)
    """
    out = []
    for v, c in claims.items():
        rt = runs[v]
        stopped = int((rt["status"] != "complete").sum())
        d = c[["claim", "statement", "binding", "op", "value", "threshold", "margin", "pass", "measured"]].copy()
        d.insert(0, "variant", v)
        d["runs"] = len(rt)
        d["runs_not_complete"] = stopped
        out.append(d)
    return pd.concat(out, ignore_index=True)


def _label(v: str, default: str, diagnostic=(), paper_grids=()) -> str:
    tags = [t for t, on in (("default", v == default), ("diagnostic", v in diagnostic),
                            ("paper grids", v in paper_grids)) if on]
    return v + (f" ({', '.join(tags)})" if tags else "")


def matrix_markdown(m: pd.DataFrame, default: str, diagnostic=(), paper_grids=()) -> str:
    """Claims x variants as a Markdown table: verdict and binding number per cell.

    ``diagnostic`` variants are experiments that isolate a mechanism, not readings of the
    paper (config ``variants.diagnostic``); ``paper_grids`` variants ran the paper's own
    grids and seeds, the others the coarser ``variants.grids``.
    """
    variants = list(dict.fromkeys(m["variant"]))
    heads = [_label(v, default, diagnostic, paper_grids) for v in variants]
    lines = [f"# Claims under each model variant (default: {default})", "",
             "Each cell: holds / fails, the binding number and its threshold. Columns marked "
             "'paper grids' ran the paper's grids and seeds, the others `variants.grids`; a "
             "'diagnostic' variant isolates a mechanism and is not a reading of the paper.", "",
             "| claim | " + " | ".join(heads) + " |", "|---|" + "---|" * len(variants)]
    for claim, g in m.groupby("claim", sort=True):
        g = g.set_index("variant")
        cells = []
        for v in variants:
            r = g.loc[v]
            num = "nan" if not np.isfinite(r["value"]) else f"{r['value']:.3g}"
            cells.append(f"{'holds' if r['pass'] else 'fails'} ({r['binding']} {num} {r['op']} {r['threshold']:.3g})")
        lines.append(f"| {claim} | " + " | ".join(cells) + " |")
    tot = m.groupby("variant")["pass"].sum()
    lines.append("| **holding** | " + " | ".join(f"**{int(tot[v])} / {int((m['variant'] == v).sum())}**" for v in variants) + " |")
    runs = m.groupby("variant")[["runs", "runs_not_complete"]].first()
    lines.append("| runs not complete | " + " | ".join(f"{int(runs.loc[v, 'runs_not_complete'])} of {int(runs.loc[v, 'runs'])}"
                                                   for v in variants) + " |")
    return "\n".join(lines) + "\n"


def render_matrix(m: pd.DataFrame, png: str, default: str, diagnostic=()) -> None:
    """Heat map: claims (rows) x variants (columns), coloured by the signed margin relative
    to the threshold (blue holds, red fails), the verdict written in each cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variants = list(dict.fromkeys(m["variant"]))
    claims = sorted(m["claim"].unique())
    rel = np.full((len(claims), len(variants)), np.nan)
    ok = np.zeros_like(rel, dtype=bool)
    for i, c in enumerate(claims):
        for j, v in enumerate(variants):
            r = m[(m["claim"] == c) & (m["variant"] == v)].iloc[0]
            rel[i, j] = np.clip(r["margin"] / max(abs(r["threshold"]), 0.1), -1, 1) if np.isfinite(r["margin"]) else -1
            ok[i, j] = bool(r["pass"])
    fig, ax = plt.subplots(figsize=(1.2 + 1.05 * len(variants), 0.8 + 0.32 * len(claims)))
    im = ax.imshow(rel, cmap="RdBu", vmin=-1, vmax=1, aspect="auto")
    for i in range(len(claims)):
        for j in range(len(variants)):
            ax.text(j, i, "holds" if ok[i, j] else "fails", ha="center", va="center", fontsize=6,
                    color="k" if abs(rel[i, j]) < 0.6 else "w")
    ax.set_xticks(range(len(variants)), [v + ("\n(default)" if v == default else "\n(diagnostic)" if v in diagnostic else "")
                                         for v in variants], fontsize=7)
    ax.set_yticks(range(len(claims)), [f"claim {c}" for c in claims], fontsize=7)
    tot = ok.sum(axis=0)
    import textwrap

    ax.set_title(textwrap.fill("claims holding: " + ", ".join(f"{v} {t}/{len(claims)}" for v, t in zip(variants, tot)),
                               width=max(40, int(10.5 * len(variants))), break_on_hyphens=False), fontsize=7)
    fig.colorbar(im, ax=ax, label="margin / |threshold| (clipped to +-1)", shrink=0.8)
    fig.tight_layout()
    fig.savefig(png, dpi=160, metadata={"Software": None})
    plt.close(fig)
