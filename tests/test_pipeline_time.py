"""benchmarks/pipeline_time.py: job seconds from a snakemake log, and what the target leaves the relaxation."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "pipeline_time.py"
_spec = importlib.util.spec_from_file_location("pipeline_time", SCRIPT)
pipeline_time = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pipeline_time)

# the shape of a snakemake 9 log: two jobs started together, finished out of order, one
# rule declared "localrule", a job still running at the end
LOG = """\
Select jobs to execute...
[Fri Dec 18 06:29:31 2026]
localrule simulate:
    output: results/runs/a/tissue.parquet
    jobid: 358
    priority: 270

[Fri Dec 18 06:29:31 2026]
rule verify_run:
    output: results/verification/b.parquet
    jobid: 12

[Fri Dec 18 06:29:52 2026]
Finished jobid: 12 (Rule: verify_run)
1 of 4 steps (25%) done
[Fri Dec 18 06:29:53 2026]
localrule summarise:
    jobid: 548

[Fri Dec 18 06:30:07 2026]
Finished jobid: 358 (Rule: simulate)
[Fri Dec 18 06:30:08 2026]
Finished jobid: 548 (Rule: summarise)
[Fri Dec 18 06:30:09 2026]
localrule simulate:
    jobid: 359
"""


def test_job_seconds_pairs_each_finish_with_its_own_start():
    jobs = pipeline_time.job_seconds(LOG.splitlines())
    assert jobs == {"verify_run": [21.0], "simulate": [36.0], "summarise": [15.0]}


def test_report_mode_prints_the_rules_and_refuses_a_missing_log(tmp_path):
    log = tmp_path / "snakemake.log"
    log.write_text(LOG)
    r = subprocess.run([sys.executable, str(SCRIPT), "--report", str(log)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert "job seconds: 72 in 3 jobs" in r.stdout and "simulate" in r.stdout
    r = subprocess.run([sys.executable, str(SCRIPT), "--report", str(tmp_path / "none.log")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--report: no such log" in r.stderr


def test_run_watched_counts_the_process_own_cpu_not_its_childrens(tmp_path):
    """A parent that busy-loops ~1 s and a child that busy-loops ~1.5 s: about 1 s is the parent's."""
    code = ("import subprocess, sys, time\n"
            "child = subprocess.Popen([sys.executable, '-c', "
            "'import time\\nt = time.process_time()\\nwhile time.process_time() - t < 1.5: pass'])\n"
            "t = time.process_time()\n"
            "while time.process_time() - t < 1.0: pass\n"
            "child.wait(); print('done')\n")
    rc, cpu = pipeline_time.run_watched([sys.executable, "-c", code], tmp_path, tmp_path / "log", every=0.1)
    assert rc == 0 and (tmp_path / "log").read_text().strip() == "done"
    assert 0.9 <= cpu < 1.4


def test_own_cpu_seconds_of_a_process_that_is_gone():
    assert pipeline_time.own_cpu_seconds(2 ** 22 + 7) is None   # above Linux's largest pid_max


def test_relaxation_budget_of_the_target():
    # 4696 job seconds of which 3353 relaxing: 1343 s of other work, 11.2 min on 2 cores; 15 min
    # leaves 1800 - 1343 = 457 s of relaxation, 7.3x less than 3353
    b = pipeline_time.relaxation_budget(4696.0, 3353.0, target=900.0, cores=2)
    assert b["floor"] == pytest.approx(671.5)
    assert b["allowed"] == pytest.approx(457.0)
    assert b["factor"] == pytest.approx(3353.0 / 457.0)
    # other work alone beyond the target: no relaxation fits
    b = pipeline_time.relaxation_budget(4000.0, 1000.0, target=900.0, cores=2)
    assert b["allowed"] == -1200.0 and b["factor"] == float("inf")


def test_verification_relaxation_counts_both_stages_of_every_run(tmp_path):
    import pandas as pd

    assert pipeline_time.verification_relax_seconds(tmp_path) == 0.0
    for name, pred in (("a", [0.5, 0.25]), ("b/c", None)):
        f = tmp_path / "verification" / "runs" / name
        f.mkdir(parents=True)
        cols = {"seconds": [1.0, 2.0]}
        if pred is not None:
            cols["predictor_seconds"] = pred
        pd.DataFrame(cols).to_parquet(f / "tissue.parquet")
    assert pipeline_time.verification_relax_seconds(tmp_path) == pytest.approx(3.75 + 3.0)
