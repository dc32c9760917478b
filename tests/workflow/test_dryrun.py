"""The workflow's DAG: `snakemake -n` lists every job for both configurations, quickly."""
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _dry(*args):
    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "snakemake", *args, "-n", "--quiet", "rules"],
                         cwd=ROOT, capture_output=True, text=True)
    return out, time.perf_counter() - t


@pytest.mark.parametrize("configfile", [None, "config/ci.yaml"])
def test_dry_run_lists_every_figure(configfile):
    args = ["all", "--forceall"] + (["--configfile", configfile] if configfile else [])
    out, seconds = _dry(*args)
    assert out.returncode == 0, out.stderr[-2000:]
    text = out.stdout + out.stderr
    for rule in ("fig_feedbackGrowth", "fig_cellDistorted2d", "tab_growthratiotable", "claims"):
        assert rule in text, rule


def test_one_figure_alone_needs_only_its_runs():
    out, _ = _dry("fig_feedbackGrowth", "--configfile", "config/ci.yaml", "--forceall")
    assert out.returncode == 0, out.stderr[-2000:]
    text = out.stdout + out.stderr
    assert "fig_feedbackGrowth" in text
    assert "fig_varyBending" not in text and "claims" not in text


def test_bad_config_is_refused_before_any_job(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "config/ci.yaml").read_text().replace("replicates: 1", "replicates: 0"))
    out, _ = _dry("all", "--configfile", str(bad))
    assert out.returncode != 0
    assert "replicates" in (out.stdout + out.stderr)


@pytest.mark.parametrize("old, new, names", [
    ("lattice: {rings: 7}", "lattice: {rings: 1}", "lattice.rings"),
    ("lattice: {rings: 7}", "lattice: {ring: 7}", "ring"),
    ("seed: 1\n", "seed: 9223372036854775808\n", "seed"),
    ("area_start: 308.5", "area_start: 400.0", "area_start"),
    ("scene: ci\n", "scene: '..'\n", ".."),
    ("growth: {feedback_exempt: none}", "growth: {feedback_exempt: none, eta: 2.0}", "base.growth.eta"),
    ("seed: 1\nreplicates", "seed: 1\nreplicates", None),   # the unchanged config passes
    ("fixed-base: {growth: {feedback_exempt: fixed_base}}", "fixed-base: {growth: {feedback_exempt: nothing}}",
     "feedback_exempt"),
    ("replicates: 1\n", "replicates: 1\nseed: 2\n", "duplicate key 'seed'"),   # issue 11 class 3, config side
])
def test_values_that_would_fail_in_a_job_are_refused_by_a_dry_run(tmp_path, old, new, names):
    """Issue 11 class 9: every run's full scene is validated when the DAG is built."""
    text = (ROOT / "config/ci.yaml").read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    out, _ = _dry("all", "--configfile", str(bad))
    if names is None:
        assert out.returncode == 0, out.stderr[-2000:]
    else:
        assert out.returncode != 0
        assert names in (out.stdout + out.stderr)
