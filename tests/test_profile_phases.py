"""benchmarks/profile.py --phases: the functions it attributes a run's seconds to are found."""
from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("benchmark_profile", ROOT / "benchmarks" / "profile.py")
profile = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(profile)


def test_phases_find_the_kernel_and_the_factor(tmp_path):
    # L = 3 with the Hessian preconditioner from the first evaluation: every phase is exercised
    scene = profile.paper_scene(3, relax={"precondition": "hessian", "precondition_after": 0}, max_time=8.0)
    r = profile.phases(scene, tmp_path / "run")
    # every recorded evaluation is one kernel call; the kernel also serves the Hessians' differences
    assert r["energy kernel"]["calls"] >= r["recorded_evaluations"] > 0
    assert r["sparse factorisation"]["calls"] >= 1 and r["factor solves"]["calls"] >= 1
    assert r["L-BFGS two-loop"]["calls"] >= 1
    assert r["L-BFGS line search and pair update"]["calls"] >= 1
    parts = sum(r[p]["seconds"] for p in [*profile.PHASES, "everything else"])
    assert abs(parts - r["total_seconds"]) < 1e-9 and r["everything else"]["seconds"] > 0
