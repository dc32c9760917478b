"""benchmarks/kernel_spread.py: arm settings, the distance between two runs, and a repeat."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("benchmark_kernel_spread", ROOT / "benchmarks" / "kernel_spread.py")
spread = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(spread)


def test_arm_settings_nest_dotted_keys_and_read_json_values():
    over = spread.parse_arm(["relax.gtol=1e-6", "relax.precondition_share=run", "growth.eta=0",
                             "output.vertices_every=5"])
    assert over == {"relax": {"gtol": 1e-6, "precondition_share": "run"}, "growth": {"eta": 0},
                    "output": {"vertices_every": 5}}
    assert spread.parse_arm([]) == {}


@pytest.mark.parametrize("item", ["relax.gtol", "=1", "relax.=1", ".gtol=1"])
def test_a_malformed_setting_is_refused_with_its_text(item):
    with pytest.raises(ValueError, match="KEY=VALUE"):
        spread.parse_arm([item])


def test_a_value_cannot_also_be_a_section():
    with pytest.raises(ValueError, match="section"):
        spread.parse_arm(["relax=1", "relax.gtol=1e-6"])


def test_an_out_of_range_setting_fails_before_any_run(capsys):
    assert spread.main(["--rings", "3", "--seeds", "1", "--arm", "x", "relax.gtol=-1"]) == 2
    assert "relax.gtol" in capsys.readouterr().err


def test_compare_matches_steps_by_number():
    a = pd.DataFrame({"step": [0, 1, 2, 3], "height": [1.0, 1.1, 1.3, 1.6]})
    b = pd.DataFrame({"step": [0, 2, 3], "height": [1.0, 1.2, 1.5]})   # step 1 missing
    c = spread.compare(a, b)
    assert c["steps_a"] == 4 and c["steps_b"] == 3
    assert c["dh_max"] == pytest.approx(0.1)          # steps 2 and 3; by position it would be 0.2
    assert c["dh_end"] == pytest.approx(0.1)          # last rows: 1.6 against 1.5
    assert spread.compare(a, a)["dh_max"] == 0.0


def test_relaxation_cost_counts_both_heun_stages():
    t = pd.DataFrame({"seconds": [1.0, 2.0], "predictor_seconds": [0.5, 0.5],
                      "evaluations": [10, 20], "predictor_evaluations": [3, 4]})
    assert spread.relax_cost(t) == (4.0, 37)


def test_the_same_kernels_repeat_a_run_exactly(tmp_path):
    # the benchmark's premise: under one kernel set a run is deterministic, so any |dh| it
    # prints is the kernels' (a nondeterministic child, or a scene it did not pass, fails here)
    scene = spread.scene_for(3, 8.0, 2, {"stop": {"max_steps": 3}})
    assert scene["seed"] == 2 and scene["stop"]["max_steps"] == 3
    t1 = spread.run_one(scene, tmp_path / "one", None)
    t2 = spread.run_one(scene, tmp_path / "two", None)
    assert len(t1) == 4
    c = spread.compare(t1, t2)
    assert c["dh_max"] == 0.0 and c["dh_end"] == 0.0
    np.testing.assert_array_equal(t1["energy_total"].to_numpy(), t2["energy_total"].to_numpy())
