"""The small CI pipeline, end to end (run by .ci/run after the unit tests).

1. `snakemake -j2 all --configfile config/ci.yaml` from scratch: every figure, both tables,
   the claims.
2. Its Table S2 and claims numbers are compared with the references committed in
   tests/data/ci_reference/ (tolerances below, stated per quantity).
3. Every simulation is run again with the same seeds; the run tables must be identical.

Prints one line per check and a closing 'N passed, M failed' line; exits non-zero on a
failure. `--update-reference` rewrites the references from the current results instead.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from simulator.io import TIMING_COLUMNS  # noqa: E402
from simulator.layout import PARAMS, find_run_folders  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
REF = ROOT / "tests/data/ci_reference"
RUNS = ROOT / "results/ci/runs/ci"
# Same code, same seeds, same machine kind: the numbers should agree to round-off. The
# tolerances allow for a different BLAS/CPU summation order, not for a different result.
RTOL_TABLE = 1e-6
RTOL_CLAIMS = 1e-6


def snakemake(*args) -> float:
    t = time.perf_counter()
    cmd = [sys.executable, "-m", "snakemake", *args, "-j2", "--configfile", "config/ci.yaml"]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if res.returncode != 0:
        print(res.stdout[-3000:], res.stderr[-6000:], sep="\n")
        raise SystemExit(f"snakemake {' '.join(args)} failed")
    return time.perf_counter() - t


def numbers(text: str) -> np.ndarray:
    import re

    return np.array([float(x) for x in re.findall(r"-?\d+\.?\d*(?:e-?\d+)?", str(text))])


def undocumented_columns(root: Path) -> dict[str, list[str]]:
    """Every CSV and Parquet file under ``root`` -> its columns that the data dictionary
    (simulator.columns) lacks; only files with such columns are listed."""
    import pyarrow.parquet as pq

    from simulator import columns

    out = {}
    for f in sorted(root.rglob("*")):
        if f.suffix not in (".csv", ".parquet") or not f.is_file():
            continue
        names = pq.read_schema(f).names if f.suffix == ".parquet" else list(pd.read_csv(f, nrows=0).columns)
        missing = columns.undocumented(names, columns.table_of(f))
        if missing:
            out[str(f.relative_to(ROOT))] = missing
    return out


def columns_check() -> tuple[str, bool, str]:
    """The check that every table of the CI configuration is documented; prints the gaps."""
    root = ROOT / "results/ci"
    files = [f for f in root.rglob("*") if f.suffix in (".csv", ".parquet")]
    gaps = undocumented_columns(root)
    names = sorted({c for v in gaps.values() for c in v})
    for f, cols in gaps.items():
        print(f"undocumented columns in {f}: {', '.join(cols)}")
    detail = f"{len(names)} undocumented: {', '.join(names)}" if names else "none undocumented"
    return ("every column of every CSV/Parquet under results/ci is in the data dictionary (simulator/columns.py)",
            bool(files) and not gaps, f"{len(files)} files; {detail}")


def run_folders() -> list[Path]:
    """Every run folder of the CI configuration (the folders holding a tissue.parquet, at
    any depth below RUNS)."""
    return find_run_folders(RUNS)


def hive_path(folder: Path) -> bool:
    """True if a run folder is RUNS/key=value/.../seed=N, one level per parameter."""
    parts = folder.relative_to(RUNS).parts
    return len(parts) == len(PARAMS) and [p.split("=", 1)[0] for p in parts] == PARAMS and \
        all("=" in p for p in parts)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--update-reference", action="store_true")
    ap.add_argument("--columns-only", action="store_true",
                    help="only check the data dictionary against the existing results/ci (no snakemake)")
    args = ap.parse_args()
    if args.columns_only:
        name, ok, detail = columns_check()
        print(f"{'PASS' if ok else 'FAIL'}  {name}  {detail}")
        return 0 if ok else 1
    checks: list[tuple[str, bool, str]] = []
    for d in ("results/ci/runs/ci", "results/ci/figures", "results/ci/tables", "results/ci/claims.csv"):
        p = ROOT / d
        shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
    paper = ROOT / "results/figures"
    paper_before = {f.name: f.stat().st_mtime_ns for f in paper.glob("*")} if paper.is_dir() else {}
    seconds = snakemake("all")
    paper_after = {f.name: f.stat().st_mtime_ns for f in paper.glob("*")} if paper.is_dir() else {}
    checks.append(("the CI configuration leaves the paper's results/figures untouched", paper_before == paper_after,
                   f"{len(paper_after)} paper files"))
    print(f"ci pipeline: snakemake all took {seconds:.0f} s")
    figs = sorted((ROOT / "results/ci/figures").glob("*.png"))
    checks.append(("every figure rendered (25 of the paper, 3 of ours)", len(figs) == 28, f"{len(figs)} PNGs"))
    checks.append(columns_check())
    t2 = pd.read_csv(ROOT / "results/ci/tables/table_s2.csv")
    cl = pd.read_csv(ROOT / "results/ci/claims.csv")
    if args.update_reference:
        REF.mkdir(parents=True, exist_ok=True)
        t2.to_csv(REF / "table_s2.csv", index=False)
        cl.to_csv(REF / "claims.csv", index=False)
        print(f"references written to {REF}")
        return 0
    r2 = pd.read_csv(REF / "table_s2.csv")
    ok = len(t2) == len(r2) and np.allclose(t2["r_g"], r2["r_g"], rtol=RTOL_TABLE, atol=0) and \
        np.allclose(t2["kappa_star_f"], r2["kappa_star_f"], rtol=RTOL_TABLE, atol=0)
    checks.append(("Table S2 r_g and kappa* match the reference (rtol 1e-6)", ok,
                   f"r_g {t2['r_g'].round(4).tolist()} vs {r2['r_g'].round(4).tolist()}"))
    rc = pd.read_csv(REF / "claims.csv")
    same_verdicts = list(cl["pass"]) == list(rc["pass"])
    checks.append(("claims: same verdicts as the reference", same_verdicts,
                   f"{int(cl['pass'].sum())} of {len(cl)} hold (reference {int(rc['pass'].sum())})"))
    close = all(len(numbers(a)) == len(numbers(b)) and np.allclose(numbers(a), numbers(b), rtol=RTOL_CLAIMS,
                                                                    atol=1e-12, equal_nan=True)
                for a, b in zip(cl["measured"], rc["measured"]))
    checks.append(("claims: measured numbers match the reference (rtol 1e-6)", close, ""))
    # determinism: rerun every simulation with the same seeds
    folders = run_folders()
    checks.append(("the runs are Hive-style key=value folders (variant=.../seed=N)", bool(folders) and
                   all(hive_path(d) for d in folders), f"{len(folders)} run folders"))
    first = {d.relative_to(RUNS): pd.read_parquet(d / "tissue.parquet") for d in folders}
    cells_first = {d.relative_to(RUNS): pd.read_parquet(d / "cells.parquet") for d in folders}
    shutil.rmtree(RUNS)
    snakemake("all", "--forcerun", "simulate")   # the figures exist, so force the runs
    identical = all(pd.read_parquet(RUNS / k / "tissue.parquet").drop(columns=TIMING_COLUMNS).equals(v.drop(columns=TIMING_COLUMNS))
                    and pd.read_parquet(RUNS / k / "cells.parquet").equals(cells_first[k]) for k, v in first.items())
    checks.append(("a second run with the same seeds gives identical tables", identical, f"{len(first)} runs"))
    t2b = pd.read_csv(ROOT / "results/ci/tables/table_s2.csv")
    checks.append(("a second run gives an identical Table S2", t2b.equals(t2), ""))
    passed = sum(ok for _, ok, _ in checks)
    for name, ok, detail in checks:
        print(f"{'PASS' if ok else 'FAIL'}  {name}  {detail}")
    print(f"ci-pipeline: {passed} passed, {len(checks) - passed} failed")
    return 0 if passed == len(checks) else 1


if __name__ == "__main__":
    sys.exit(main())
