"""Stiff and extreme cases (small versions of the verification grid): every case either
finishes with converged relaxations, or stops with a message naming the step and the cause;
no NaN is ever written, and nothing hangs (relaxations have evaluation and time caps)."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from simulator.run import SimulationError, simulate
from simulator.scene import validate

BASE = {"lattice": {"rings": 3}, "primordium": {"axial": [0, 1]},
        "growth": {"kappa_f": 0.5, "kappa_s": 0.1, "eta": 8.0},
        "stop": {"area_total": None, "area_ratio": 1.1, "max_steps": 60},
        "relax": {"max_seconds": 10.0, "max_evaluations": 5000}}
# the cases of the pipeline's verification grid (config/config.yaml), on a smaller dome
CASES = yaml.safe_load((Path(__file__).resolve().parents[1] / "config/config.yaml").read_text())[
    "verification"]["stability"]


def _merge(a, b):
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(a.get(k, {}), v) if isinstance(v, dict) else v
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_case_ends_in_one_of_two_outcomes(tmp_path, case):
    scene = validate(_merge(BASE, CASES[case]))
    try:
        out = simulate(scene, tmp_path / case, keep_partial=True)
    except SimulationError as e:   # stopped before any step could be published
        st = json.loads((tmp_path / case / "run.json").read_text())
        assert st["status"] == "failed" and str(e).startswith("step 0:") and "cell" in str(e), str(e)
        assert not list((tmp_path / case).glob("*.parquet"))
        return
    st = json.loads((out / "run.json").read_text())
    t = pd.read_parquet(out / "tissue.parquet")
    c = pd.read_parquet(out / "cells.parquet")
    assert st["status"] in ("complete", "stopped")
    if st["status"] == "complete":
        assert t["area_total"].iloc[-1] >= 1.1 * t["area_total"].iloc[0]
        tol = scene["relax"]["gtol"]
        floor = t["status"].str.endswith("_AT_FLOOR")
        assert (t["grad_norm"][~floor] < tol).all() and (t["grad_norm"][floor] < 10 * tol).all()
    else:
        last = int(t["step"].iloc[-1])
        assert f"step {last + 1}:" in st["message"] or "stop.max_steps" in st["message"], st["message"]
    geo = ["area", "perimeter", "M_major", "M_minor", "centroid_x", "centroid_y", "centroid_z", "stress_major"]
    assert np.isfinite(c[geo].to_numpy()).all()
    assert np.isfinite(t[["area_total", "volume", "height", "energy_total"]].to_numpy()).all()
