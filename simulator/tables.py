"""Tables S1 and S2 of the supplement."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import analysis
from .layout import run_label
from .scene import validate


def table_s1(base: dict, defaults: dict, grids: dict, seed: int, replicates: int) -> pd.DataFrame:
    """The parameters every run shares, read from the validated scene (defaults filled)."""
    sc = validate({**base, "growth": {**base.get("growth", {}), "kappa_f": defaults["kappa_f"],
                                      "kappa_s": defaults["kappa_s"]}})
    m, g = sc["mechanics"], sc["growth"]
    L = sc["lattice"]["rings"]
    rates = grids["eta_sweep"]["rates"]
    rows = [
        ("mu", "elastic stiffness", m["mu"]),
        ("mu_b", "bending stiffness", defaults["mu_b"]),
        ("P", "pressure", m["pressure"]),
        ("gamma", "growth noise, uniform in [-a, a]: a", g["noise"]),
        ("lambda", "Lame's first parameter (main runs)", defaults["lam"]),
        ("kappa_f (r_g 9.4 set)", "primordium input rate", rates["rg9.4"][0]),
        ("kappa_s (r_g 9.4 set)", "meristem input rate", rates["rg9.4"][1]),
        ("kappa_f (r_g 4.8 set)", "primordium input rate", rates["rg4.8"][0]),
        ("kappa_s (r_g 4.8 set)", "meristem input rate", rates["rg4.8"][1]),
        ("L", "lattice rings", L),
        ("cells", "number of cells", 3 * L * (L - 1) + 1),
        ("dt", "growth time step", g["dt"]),
        ("stress", "stress in the feedback", g["stress"]),
        ("driver", "growth driver", g["driver"]),
        ("rest_frame", "rest-shape frame", m["rest_frame"]),
        ("mixed_area", "bending node areas", m["mixed_area"]),
        ("gap_smoothing", "elastic cone smoothing", m["gap_smoothing"]),
        ("barrier", "fan barrier (phi_min, k)", f"{m['barrier_min']}, {m['barrier_stiffness']}"),
        ("relax.gtol", "relaxation force tolerance", sc["relax"]["gtol"]),
        ("seed", "base seed", seed),
        ("replicates", "noise replicates per grid point", replicates),
    ]
    return pd.DataFrame(rows, columns=["symbol", "meaning", "value"]).astype({"value": str})


def table_s2(runs) -> pd.DataFrame:
    """Input and fitted growth rates for the kappa_f sweep, one row per kappa_f (replicate
    mean; ``r_g_sd`` is the replicate spread)."""
    rows = []
    for r in runs:
        fit = analysis.fitted_growth_ratio(r.summary)
        kf, ks = r.rates
        rows.append({"kappa_s": ks, "kappa_f": kf, "kappa_star_s": fit["kappa_star_s"],
                     "kappa_star_f": fit["kappa_star_f"], "input_ratio": kf / ks, "r_g": fit["r_g"],
                     "final_area_total": float(r.summary["area_total"].iloc[-1]),
                     "stopped_early": r.stopped_early})
    d = pd.DataFrame(rows)
    g = d.groupby(["kappa_s", "kappa_f"], as_index=False)
    out = g.agg(kappa_star_s=("kappa_star_s", "mean"), kappa_star_f=("kappa_star_f", "mean"),
                input_ratio=("input_ratio", "first"), r_g=("r_g", "mean"), r_g_sd=("r_g", "std"),
                final_area_total=("final_area_total", "mean"), stopped_early=("stopped_early", "any"))
    out["r_g_sd"] = out["r_g_sd"].fillna(0.0)
    return out.sort_values("kappa_f").reset_index(drop=True)


def to_markdown(t: pd.DataFrame, title: str) -> str:
    def fmt(v):
        if isinstance(v, (float, np.floating)):
            return f"{v:.5g}"
        return str(v)
    head = "| " + " | ".join(t.columns) + " |\n|" + "---|" * len(t.columns) + "\n"
    body = "".join("| " + " | ".join(fmt(v) for v in row) + " |\n" for row in t.itertuples(index=False))
    return f"# {title}\n\n{head}{body}"


def render_table(t: pd.DataFrame, png: str, title: str) -> None:
    """The table as a picture (for the report)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = [[f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v) for v in row]
             for row in t.itertuples(index=False)]
    fig, ax = plt.subplots(figsize=(1.0 + 0.95 * len(t.columns), 0.6 + 0.22 * len(t)))
    ax.axis("off")
    tab = ax.table(cellText=cells, colLabels=list(t.columns), loc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(7)
    ax.set_title(title, fontsize=9)
    fig.savefig(png, dpi=160, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)


def benchmark_files(benchmarks_dir) -> dict[str, Path]:
    """Snakemake's benchmark files of the runs, by run label (:func:`simulator.layout.run_label`):
    ``<benchmarks_dir>/variant=.../seed=1.tsv`` is the benchmark of the run folder
    ``.../variant=.../seed=1``."""
    return {run_label(p.with_suffix("")): p for p in sorted(Path(benchmarks_dir).rglob("*.tsv"))}


def run_statistics(folders, benchmarks_dir) -> pd.DataFrame:
    """One row per run: status, steps, final A_T, Snakemake wall time (if benchmarked),
    relaxation seconds and evaluations, worst final force, and the cost distribution of
    :func:`simulator.analysis.cost_statistics` (hard steps and their time share); slowest first.

    Parameters
    ----------
    folders : list of Path
        Run folders; each row's ``run`` is the folder's label (its ``key=value`` path).
    benchmarks_dir : Path
        Where the simulate rule's benchmarks are (:func:`benchmark_files`).
    """
    import json

    bench = benchmark_files(benchmarks_dir)
    rows = []
    for f in folders:
        t = pd.read_parquet(f / "tissue.parquet")
        st = json.loads((f / "run.json").read_text()) if (f / "run.json").exists() else {}
        b = bench.get(run_label(f))
        wall = float(pd.read_csv(b, sep="\t")["s"].iloc[0]) if b is not None else float("nan")
        rows.append({"run": run_label(f), "status": st.get("status", "?"), "steps": int(t["step"].iloc[-1]),
                     "final_area_total": float(t["area_total"].iloc[-1]), "wall_seconds": wall,
                     "relax_seconds": analysis.relax_seconds(t),
                     "evaluations": analysis.relax_evaluations(t),
                     "evaluations_per_step": float(t["evaluations"].iloc[1:].mean()) if len(t) > 1 else float("nan"),
                     "worst_final_force": float(t["grad_norm"].max()), **analysis.cost_statistics(t),
                     "message": st.get("message", "")})
    return pd.DataFrame(rows).sort_values("wall_seconds", ascending=False, na_position="last").reset_index(drop=True)
