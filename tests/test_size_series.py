"""benchmarks/size_series.py: run folders and the scene of each eta."""
from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("benchmark_size_series", ROOT / "benchmarks" / "size_series.py")
series = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(series)


def test_the_paper_eta_keeps_the_folders_made_before_the_option():
    assert series.folder(57, "laplace", "auto").name == "size_L57_laplace_auto"
    assert series.folder(57, "laplace", "auto", 8.0).name == "size_L57_laplace_auto"
    assert series.folder(57, "laplace", "auto", 0.0).name == "size_L57_laplace_auto_eta0"
    assert series.folder(10, "none", "hessian", 2.5).name == "size_L10_none_hessian_eta2.5"


def test_measure_reports_the_eta_of_its_folder(tmp_path, monkeypatch):
    import json

    import pandas as pd

    monkeypatch.setattr(series, "OUT", tmp_path)
    f = series.folder(3, "laplace", "auto", 0.0)
    f.mkdir()
    pd.DataFrame({"step": [0, 1, 2], "time": [0.0, 4.0, 8.0], "n_cells": [19] * 3, "seconds": [0.1, 0.2, 0.3],
                  "predictor_seconds": [0.0, 0.1, 0.1], "evaluations": [10, 20, 30],
                  "predictor_evaluations": [0, 5, 5], "hessians": [0, 0, 1], "predictor_hessians": [0, 1, 0]}
                 ).to_parquet(f / "tissue.parquet")
    (f / "benchmark.json").write_text(json.dumps({"wall_seconds": 1.0, "peak_mib": 100.0, "load_after": 0.5}))
    (f / "run.json").write_text(json.dumps({"status": "complete", "message": ""}))
    assert series.measure(3, "laplace", "auto", 8.0) is None       # the eta 8 folder is another run
    row = series.measure(3, "laplace", "auto", 0.0)
    assert row["eta"] == 0.0 and row["hessians"] == 2 and row["growth_time"] == 8.0
    assert "| 0 |" in series.report([row])
