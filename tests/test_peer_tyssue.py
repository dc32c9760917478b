"""benchmarks/peer_tyssue.py without tyssue: one skip line, exit 0, ours still timed."""
from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "peer_tyssue.py"


def _run(python: str, out: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, TYSSUE_PYTHON=python)
    return subprocess.run([sys.executable, str(SCRIPT), "--quick", "--budget", "0.2", "--out", str(out)],
                          capture_output=True, text=True, env=env, timeout=120)


def _check(r: subprocess.CompletedProcess, out: Path, why: str) -> None:
    assert r.returncode == 0, r.stderr
    skip = [line for line in r.stdout.splitlines() if line.startswith("tyssue skipped:")]
    assert len(skip) == 1 and why in skip[0], r.stdout
    assert "load average" in r.stdout
    report = json.loads(out.read_text())
    assert why in report["tyssue_skipped"]
    (row,) = report["rows"]
    assert set(row) == {"ours"}
    assert row["ours"]["cells"] == 37
    sec = row["ours"]["seconds"]
    assert math.isfinite(sec) and sec > 0


def test_missing_interpreter_skips(tmp_path):
    missing = tmp_path / "no-such-venv" / "bin" / "python"
    out = tmp_path / "peer.json"
    _check(_run(str(missing), out), out, f"no interpreter at {missing}")


def test_interpreter_without_tyssue_skips(tmp_path):
    if importlib.util.find_spec("tyssue") is not None:
        pytest.skip("tyssue is importable by the main interpreter")
    out = tmp_path / "peer.json"
    _check(_run(sys.executable, out), out, "cannot import tyssue")
