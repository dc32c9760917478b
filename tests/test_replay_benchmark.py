"""benchmarks/replay.py: a captured relaxation replays to the state the run reached."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("benchmark_replay", ROOT / "benchmarks" / "replay.py")
replay = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(replay)


def test_replayed_relaxations_end_where_the_run_did(tmp_path):
    # plain L-BFGS: in the run no factor is shared between relaxations, so a replay from the
    # captured start must repeat each one exactly (a missing or altered input would not)
    f = tmp_path / "cap.npz"
    n = replay.capture(f, rings=3, eta=8.0, seed=2, every=3, min_evaluations=0, max_time=12.0,
                       relax={"precondition": "none"})
    assert n >= 3
    model, settings, cases, ended = replay.load(f)
    assert settings.precondition == "none" and len(cases) == n
    from simulator.relax import relax

    for (topo, rest, X0, fixed), (energy, evaluations) in zip(cases, ended):
        r = relax(model, topo, rest, X0, fixed, settings)
        assert r.evaluations == evaluations and r.energy == energy
    a = replay.replay(model, settings, cases, "none", repeat=2)
    assert a["evaluations"] == sum(e for _, e in ended) and a["relaxations"] == n
    # the fingerprint sees a round-off-size change of one start
    topo, rest, X0, fixed = cases[0]
    X1 = X0.copy()
    X1[~fixed] *= 1 + 1e-13
    b = replay.replay(model, settings, [(topo, rest, X1, fixed), *cases[1:]], "none", repeat=1)
    assert len(a["sha1"]) == 40 and a["sha1"] != b["sha1"]


def test_replay_refuses_a_missing_capture(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        replay.main(["replay", str(tmp_path / "none.npz")])
    assert e.value.code == 2 and "no capture file" in capsys.readouterr().err
