"""Time-step error at the paper's tissue size (L = 10), next to the L = 7 verification study.

Runs the default scene (r_g 4.8, eta 8) without noise with Euler dt = 1 and 1/2 and Heun
dt = 8, 4 and 2, and prints h at A_T = 800 and 850 with its error against two extrapolations:
Richardson of the Euler pair (first order) and of the finest Heun pair (second order). Five
L = 10 runs, ~6 min on 2 cores.

    python benchmarks/timestep_check.py [--jobs 2]
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CASES = [("euler", 1.0), ("euler", 0.5), ("heun", 8.0), ("heun", 4.0), ("heun", 2.0)]


def one(case):
    import pandas as pd

    from simulator import analysis, run, scene

    integrator, dt = case
    d = copy.deepcopy(scene.load_scene(ROOT / "config/scenes/default.yaml").data)
    d["growth"].update(noise=0.0, integrator=integrator, dt=dt)
    d["stop"]["area_total"] = 851.0
    out = Path(tempfile.mkdtemp()) / "run"
    t = time.perf_counter()
    run.simulate(scene.validate(d), out, progress=False)
    wall = time.perf_counter() - t
    T, C = pd.read_parquet(out / "tissue.parquet"), pd.read_parquet(out / "cells.parquet")
    S = analysis.run_summary(T, C)
    return [{"case": f"{integrator}_dt{dt:g}", "integrator": integrator, "dt": dt, "seconds": round(wall, 1),
             "area_total": a, "height": analysis.value_at_area(S, "height", a)} for a in (800.0, 850.0)]


def main():
    import pandas as pd

    from simulator.verify import extrapolate_time_step

    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    with ProcessPoolExecutor(args.jobs) as ex:
        rows = [r for rs in ex.map(one, CASES) for r in rs]
    d = extrapolate_time_step(pd.DataFrame(rows))   # the same arithmetic as `snakemake verify`
    for r in d.to_dict("records"):
        print(json.dumps(r))


if __name__ == "__main__":
    main()
