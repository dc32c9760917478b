"""Whole runs under the authors' relaxation (SubPlex) against ours (L-BFGS), judged on claims 4, 11, 17.

    python benchmarks/authors_whole_run.py run [--rings 5] [--integrator euler] [--seeds 1 2 3] [--jobs 2]
    python benchmarks/authors_whole_run.py report [--rings 5] [--integrator euler] [--seeds 1 2] [--csv OUT.csv] [--figure OUT.png]
    python benchmarks/authors_whole_run.py --smoke [--out DIR]   # L = 3, one growth step per arm (CI)

Each run is the paper's scene (benchmarks/profile.py ``paper_scene``: dt 4, A_T x 850/665,
feedback in every cell, the primordium at the L = 10 dome's relative place) at ``--rings`` rings,
size-scaled (``mechanics.size_scaling: laplace``, the L = 10 dome's mechanical regime), in three
settings: r_g 4.8 rates at eta 0 and at eta 8, and the eta-0 run at kappa_f 0.7, kappa_s 0.05 that
claim 11 compares with (the rg-sweep run whose fitted r_g is nearest 9.6 at L = 10). Every
setting runs twice, relaxed by our L-BFGS (the default settings) and by NLopt's SubPlex as the
authors ran it (xtol_abs 1e-5, initial step 1e-3, no evaluation cap; 1 h per relaxation at most),
for each seed of ``--seeds``. The integrator is ``--integrator`` in both arms: Euler (the authors'
engine's, one relaxation per growth step; the default here, as SubPlex makes a relaxation cost a
minute) or the pipeline's Heun (two relaxations per step, and step rejections at eta 8). Growth
law and stop are the same in both arms, so the relaxation is the only difference. A run already in benchmarks/out/authors_whole/ is read, not
rerun; an interrupted one resumes from its checkpoint.

``report`` applies claims 4, 11 and 17 (simulator.claims, thresholds of config/config.yaml) to each
arm on this reduced grid (eta 0 and 8 only: claim 4's rho is then the sign of the rise) at the run's
own A_T x 850/665, on the seed mean, and prints the per-seed numbers, the locked fractions at the
end and each arm's relaxation cost.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

OUT = ROOT / "benchmarks" / "out" / "authors_whole"
SETTINGS = {"rg4.8-eta0": {"kappa_f": 0.5, "kappa_s": 0.1, "eta": 0.0},
            "rg4.8-eta8": {"kappa_f": 0.5, "kappa_s": 0.1, "eta": 8.0},
            "rg9.6-eta0": {"kappa_f": 0.7, "kappa_s": 0.05, "eta": 0.0}}
RELAX = {"lbfgs": {},
         "sbplx": {"method": "sbplx", "xtol_abs": 1e-5, "initial_step": 1e-3, "max_evaluations": 10**9,
                   "max_seconds": 3600.0}}
AREA_RATIO = 850.0 / 665.0


INTEGRATORS = ("euler", "heun")


def folder(out: Path, rings: int, integrator: str, method: str, setting: str, seed: int) -> Path:
    return out / f"L{rings}_{integrator}_{method}_{setting}_s{seed}"


def scene_of(rings: int, integrator: str, method: str, setting: str, seed: int, max_time: float | None = None):
    from profile import paper_scene

    g = SETTINGS[setting]
    from simulator.scene import validate

    data = dict(paper_scene(rings, {"size_scaling": "laplace"}, RELAX[method], eta=g["eta"], max_time=max_time).data)
    data["name"], data["seed"] = f"authors-whole-{method}-{setting}", seed
    data["growth"] = {**data["growth"], "kappa_f": g["kappa_f"], "kappa_s": g["kappa_s"], "integrator": integrator}
    return validate(data)


def worker(arg: dict) -> None:
    from simulator import analysis
    from simulator.run import simulate

    out = Path(arg["folder"])
    scene = scene_of(arg["rings"], arg["integrator"], arg["method"], arg["setting"], arg["seed"], arg.get("max_time"))
    t0 = time.process_time()
    partial = (out / "run.json").exists()
    simulate(scene, out, resume=partial, progress=False, keep_partial=True, checkpoint_every=1)
    if (out / "tissue.parquet").exists():
        analysis.write_summary(out)
    (out / "benchmark.json").write_text(json.dumps({"cpu_seconds_this_call": time.process_time() - t0,
                                                    "load_after": os.getloadavg()[0]}))


def _busy(f: Path) -> bool:
    """Whether a running simulation holds the run folder ``f``."""
    from simulator.run_lock import RunFolderBusy, RunLock

    if not f.is_dir():
        return False
    try:
        with RunLock(f):
            return False
    except RunFolderBusy:
        return True


def run(rings: int, integrator: str, seeds: list[int], jobs: int, out: Path, max_time: float | None = None,
        settings: list[str] | None = None) -> None:
    """Every (method, setting, seed) not already done (``settings`` in this order, all by
    default), every L-BFGS run first, ``jobs`` at a time. A run whose folder is locked by a
    running simulation is left to it."""
    order = settings or list(SETTINGS)
    todo = [("lbfgs", s, seed) for seed in seeds for s in order] + [("sbplx", s, seed) for seed in seeds for s in order]
    todo = [t for t in todo if not (folder(out, rings, integrator, *t) / "benchmark.json").exists()
            and not _busy(folder(out, rings, integrator, *t))]
    running: list[subprocess.Popen] = []
    others = [f for f in out.glob("L*_*_s*") if _busy(f)]   # runs of another runner share the jobs
    for m, s, seed in todo:
        while len(running) + len(others) >= jobs:
            running = [p for p in running if p.poll() is None]
            others = [f for f in others if _busy(f)]
            time.sleep(5)
        f = folder(out, rings, integrator, m, s, seed)
        f.parent.mkdir(parents=True, exist_ok=True)
        arg = json.dumps({"rings": rings, "integrator": integrator, "method": m, "setting": s, "seed": seed, "folder": str(f),
                          "max_time": max_time})
        log = open(f.parent / f"{f.name}.log", "w")
        running.append(subprocess.Popen([sys.executable, __file__, "_worker", arg], stdout=log, stderr=log))
        print(f"started {f.name}", flush=True)
    for p in running:
        p.wait()


def _runs(out: Path, rings: int, integrator: str, method: str, setting: str,
          seeds: list[int] | None = None) -> list[SimpleNamespace]:
    runs = []
    for f in sorted(p for p in out.glob(f"L{rings}_{integrator}_{method}_{setting}_s*") if p.is_dir()):
        if seeds is not None and int(f.name.rsplit("_s", 1)[1]) not in seeds:
            continue
        if (f / "summary.parquet").exists() and (f / "benchmark.json").exists():
            runs.append(SimpleNamespace(summary=pd.read_parquet(f / "summary.parquet"), folder=f,
                                        status=json.loads((f / "run.json").read_text()).get("status")))
    return runs


def report(rings: int, integrator: str, out: Path, csv: Path | None = None,
           seeds: list[int] | None = None) -> pd.DataFrame:
    """Claims 4, 11 and 17 under each arm, and the per-seed numbers behind them."""
    import yaml

    from simulator import analysis, claims

    params = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    T = {k: float(v["value"]) for k, v in params["claims"]["thresholds"].items()}
    rows, verdicts = [], []
    for method in RELAX:
        by = {s: _runs(out, rings, integrator, method, s, seeds) for s in SETTINGS}
        reference = "own"
        if method != "lbfgs" and not by["rg9.6-eta0"]:
            # claim 11's eta-0 reference relaxed by L-BFGS: at eta 0 nothing locks, and the two
            # arms end within 1e-4 of h of each other (the r_g 4.8 eta-0 pairs, printed below)
            by["rg9.6-eta0"], reference = _runs(out, rings, integrator, "lbfgs", "rg9.6-eta0", seeds), "lbfgs"
        first = next((runs[0] for runs in by.values() if runs), None)
        if first is None:
            continue
        a1 = float(first.summary["area_total"].iloc[0]) * AREA_RATIO   # the same relaxed dome in every run
        for s, runs in by.items():
            if s == "rg9.6-eta0" and reference != "own":
                continue
            for r in runs:
                t = r.summary
                last = t.iloc[-1]
                rows.append({"method": method, "setting": s, "seed": r.folder.name.rsplit("_s", 1)[1],
                             "status": r.status, "area_end": float(last["area_total"]),
                             "h": analysis.value_at_area(t, "height", a1),
                             "A_p": analysis.value_at_area(t, "area_primordium", a1),
                             "r_g": analysis.fitted_growth_ratio(t)["r_g"],
                             "locked_meristem": analysis.value_at_area(t, "locked_meristem", a1),
                             "locked_all": analysis.value_at_area(t, "locked_all", a1),
                             "steps": int(last["step"]), "relax_seconds": analysis.relax_seconds(t),
                             "evaluations": analysis.relax_evaluations(t)})
        if not all(by.values()):
            continue
        eta = {0.0: by["rg4.8-eta0"], 8.0: by["rg4.8-eta8"]}
        for c in claims.feedback_claims(eta, 8.0, by["rg9.6-eta0"], a1, T):
            verdicts.append({"method": method, "claim": c["claim"], "holds": c["pass"], "binding": c["binding"],
                             "value": c["value"], "threshold": c["threshold"], "measured": c["measured"],
                             "claim_11_reference": reference})
    per_run = pd.DataFrame(rows)
    table = pd.DataFrame(verdicts)
    if csv is not None:
        per_run.to_csv(csv, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.max_colwidth", 90):
        print(per_run.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
        if len(per_run):
            g = per_run.groupby(["method", "setting"])[["h", "A_p", "r_g", "locked_meristem"]]
            mean, sd, n = g.mean(), g.std(ddof=1), g.size()
            print("\nseed mean (sd):")
            for key in mean.index:
                print(f"  {key[0]:6s} {key[1]:11s} n={n[key]}  " + "  ".join(
                    f"{c} {mean.loc[key, c]:.4g} ({sd.loc[key, c]:.2g})" for c in mean.columns))
        if len(per_run) and set(per_run["method"]) == {"lbfgs", "sbplx"}:
            cols = ["h", "A_p", "r_g", "locked_meristem"]
            arm = {m: per_run[per_run["method"] == m].set_index(["setting", "seed"])[cols] for m in ("lbfgs", "sbplx")}
            diff = (arm["sbplx"] - arm["lbfgs"]).dropna(how="all")
            print("\nSubPlex - L-BFGS, same scene and seed:")
            print(diff.to_string(float_format=lambda x: f"{x:+.3g}"))
        paired = paired_steps(rings, integrator, out)
        if len(paired):
            print("\nSubPlex runs (finished or not) against L-BFGS, step by step over the steps both have:")
            print(paired.to_string(index=False, float_format=lambda x: f"{x:.3g}"))
        print()
        print(table.to_string(index=False))
    return table


def figure(rings: int, integrator: str, out: Path, png: Path, seeds: list[int] | None = None) -> None:
    """Height and locked meristem fraction against A_T, seed mean and +-1 sd, both arms."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from simulator import analysis
    from simulator.plots import common

    common.apply_style()
    fig, axes = plt.subplots(1, 2, figsize=(7.2, 2.9), constrained_layout=True)
    colour = {"rg4.8-eta0": common.OI_SKY, "rg4.8-eta8": common.OI_PURPLE, "rg9.6-eta0": "0.35"}
    label = {"rg4.8-eta0": r"$r_g$ 4.8, $\eta$ 0", "rg4.8-eta8": r"$r_g$ 4.8, $\eta$ 8",
             "rg9.6-eta0": r"claim 11's reference, $\eta$ 0"}
    rows = []
    for method, style in (("lbfgs", "-"), ("sbplx", "--")):
        for s in SETTINGS:
            runs = _runs(out, rings, integrator, method, s, seeds)
            if not runs:
                continue
            a0 = float(runs[0].summary["area_total"].iloc[0])
            g = np.linspace(a0, a0 * AREA_RATIO, 30)
            band = analysis.replicate_band([analysis.on_area_grid(r.summary, g, ["height", "locked_meristem"])
                                            for r in runs])
            band["replicates"] = len(runs)
            for ax, col in zip(axes, ("height", "locked_meristem")):
                common.plot_band(ax, band, col, color=colour[s], ls=style,
                                 label=f"{label[s]}, {'L-BFGS' if method == 'lbfgs' else 'SubPlex'}")
            rows.append(band.assign(method=method, setting=s))
    axes[0].set(xlabel=r"tissue area $A_T$", ylabel="primordium height $h$")
    axes[1].set(xlabel=r"tissue area $A_T$", ylabel="locked fraction of the meristem")
    axes[0].legend(fontsize=6, frameon=False)
    fig.suptitle(f"Whole runs relaxed by L-BFGS (solid) and by the authors' SubPlex (dashed), L = {rings}, "
                 f"{integrator.capitalize()} dt 4",
                 fontsize=8)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, metadata={"Software": None})
    plt.close(fig)
    pd.concat(rows).to_csv(png.with_suffix(".csv"), index=False)


def _steps(f: Path) -> pd.DataFrame | None:
    """The tissue rows a run has written, finished (tissue.parquet) or not (its parts)."""
    if (f / "tissue.parquet").exists():
        return pd.read_parquet(f / "tissue.parquet")
    parts = sorted((f / "parts").glob("tissue-*.parquet"))
    return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True) if parts else None


def paired_steps(rings: int, integrator: str, out: Path) -> pd.DataFrame:
    """Every SubPlex run, finished or not, step by step against the L-BFGS run of the same scene
    and seed, over the steps both have: the largest |dh| and relative |dh|, and the steps at
    which the locked fraction of the meristem differs."""
    rows = []
    for f in sorted(p for p in out.glob(f"L{rings}_{integrator}_sbplx_*_s*") if p.is_dir()):
        s, ref = _steps(f), _steps(Path(str(f).replace("_sbplx_", "_lbfgs_")))
        if s is None or ref is None:
            continue
        n = min(len(s), len(ref))
        dh = np.abs(s["height"].to_numpy()[:n] - ref["height"].to_numpy()[:n])
        differ = np.flatnonzero(s["locked_meristem"].to_numpy()[:n] != ref["locked_meristem"].to_numpy()[:n])
        rows.append({"run": f.name, "finished": (f / "benchmark.json").exists(), "steps": len(s),
                     "lbfgs_steps": len(ref), "area": float(s["area_total"].iloc[n - 1]),
                     "dh_max": float(dh.max()), "dh_rel_max": float((dh / ref["height"].to_numpy()[:n]).max()),
                     "lock_differs_at": " ".join(map(str, differ)) or "-",
                     "locked_meristem_last": float(s["locked_meristem"].iloc[n - 1]),
                     "sbplx_seconds_median": float(s["seconds"].median()), "sbplx_seconds_max": float(s["seconds"].max()),
                     "sbplx_evaluations_median": float(s["evaluations"].median()),
                     "largest_end_force": float(s["grad_norm"].max())})
    return pd.DataFrame(rows)


def smoke(out: Path) -> None:
    """L = 3, one growth step of every (method, setting) for seed 1: the code path, not a result;
    the per-run table goes to ``out``/report.csv."""
    run(3, "euler", [1], 2, out, max_time=4.0)
    table = report(3, "euler", out, out / "report.csv")
    figure(3, "euler", out, out / "whole.png")
    if len(table) != 2 * 3:
        raise SystemExit(f"smoke: expected 3 claims under 2 arms, got {len(table)} rows")


def main(argv=None) -> None:
    if argv is None and len(sys.argv) > 2 and sys.argv[1] == "_worker":
        worker(json.loads(sys.argv[2]))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", nargs="?", choices=["run", "report"])
    ap.add_argument("--rings", type=int, default=5)
    ap.add_argument("--seeds", type=int, nargs="+", help="run: these seeds (default 1 2 3); report: only these")
    ap.add_argument("--integrator", choices=INTEGRATORS, default="euler",
                    help="growth.integrator of both arms, dt 4 (default euler: one relaxation per step)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--settings", nargs="+", choices=list(SETTINGS), help="these, in this order (default: all)")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--figure", type=Path, help="report: also draw h and the locked meristem fraction (PNG, and its CSV)")
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    if a.smoke:
        smoke(a.out if a.out != OUT else ROOT / "benchmarks" / "out" / "authors_whole-smoke")
    elif a.what == "run":
        run(a.rings, a.integrator, a.seeds or [1, 2, 3], a.jobs, a.out, settings=a.settings)
    elif a.what == "report":
        report(a.rings, a.integrator, a.out, a.csv, a.seeds)
        if a.figure:
            figure(a.rings, a.integrator, a.out, a.figure, a.seeds)
    else:
        ap.error("say run or report, or --smoke")


if __name__ == "__main__":
    main()
