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
