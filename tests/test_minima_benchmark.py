"""benchmarks/minima.py: its counts over observed relaxations, and the dome row it measures."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("minima", ROOT / "benchmarks" / "minima.py")
minima = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(minima)


def _row(evaluations, start, end, scale=1.0):
    return {"evaluations": evaluations, "converged": True, "lowest_start": start, "lowest_end": end,
            "negative_end": int(end < 0), "scale": scale}


def test_summarise_counts_saddle_ends_and_the_hard_relaxations_start():
    # median 100 evaluations: 600 and 900 are hard (> 5 x); -1e-7 is within the noise threshold
    rows = [_row(100, 0.1, 0.1), _row(100, -0.2, 0.1), _row(90, 0.1, -1e-7), _row(110, 0.1, -0.3),
            _row(600, -0.5, 0.2), _row(900, 0.3, 0.2), _row(100, 0.1, 0.1)]
    s = minima.summarise(rows)
    assert s["relaxations"] == 7 and s["saddle_ends"] == 1 and s["lowest_end_min"] == -0.3
    assert s["hard"] == 2 and s["hard_starting_at_negative_curvature"] == 1
    assert s["ordinary_starting_at_negative_curvature"] == 1
    assert s["hard_evaluation_share"] == pytest.approx(1500 / 2000)
    assert s["hard_lowest_start"] == [-0.5, 0.3]
    assert minima.summarise([]) == {"relaxations": 0}


def test_dome_row_of_a_saddle_dome_reports_the_escape():
    r = minima.dome_row(4)
    assert r["negative_modes"] >= 1 and r["lowest_start"] < 0 <= r["lowest_end"]
    assert r["escapes"] >= 1 and r["energy_drop"] < 0 < r["max_move"]
    assert np.isfinite(r["height_change"]) and r["escape_evaluations"] > 0
