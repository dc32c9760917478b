"""The same runs under two OpenBLAS kernel sets: how far apart they end, and what they cost.

    python benchmarks/kernel_spread.py [--rings 10] [--eta 8] [--seeds 1 2 3]
        [--arm NAME [KEY=VALUE ...]] ...

An *arm* is the paper scene (benchmarks/profile.py ``paper_scene``: Heun dt 4, grown to A_T x
850/665) with scene keys laid over it: dotted keys, values read as JSON (``relax.gtol=1e-6``,
``relax.precondition_share=\\"run\\"``; a value that is not JSON is taken as a string). Without
``--arm`` the one arm is the default scene. Every (arm, seed) runs twice, one process at a time,
one thread: under this machine's default OpenBLAS kernels and under
``OPENBLAS_CORETYPE=Sandybridge``, the other kernel set of the CI's cross-machine check
(.ci/run). Each run is a ``python -m simulator run`` child into a temporary folder.

Per run it prints the relaxation seconds and evaluations (default kernels), h at the end under
each kernel set, the largest |dh| over the steps both runs have and |dh| at the end; per arm, the
seed means and the spread (sample standard deviation) over seeds. A numerical change that is
meant to keep the CI's references should not raise the end |dh| (the CI compares the claims under
both kernel sets with tolerances derived from that spread, tests/workflow/ci_pipeline.py).
The load average is printed: timings taken under load are not timings; the arms run
interleaved (seed by seed), so a load that changes over time falls on every arm alike.
"""
from __future__ import annotations

import argparse
import functools
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from simulator import analysis  # noqa: E402

OTHER_CORETYPE = "Sandybridge"


def parse_arm(items: list[str]) -> dict:
    """Scene overrides from ``KEY=VALUE`` items (dotted keys, JSON values).

    Raises
    ------
    ValueError
        For an item without ``=`` or with an empty key part.
    """
    out: dict = {}
    for item in items:
        key, sep, text = item.partition("=")
        parts = key.split(".")
        if not sep or not all(parts):
            raise ValueError(f"arm setting {item!r}: expected KEY=VALUE with a dotted KEY, "
                             "e.g. relax.gtol=1e-6")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ValueError(f"arm setting {item!r}: {p!r} is set to a value and used as a section")
        node[parts[-1]] = value
    return out


def compare(a: pd.DataFrame, b: pd.DataFrame) -> dict:
    """How far two runs' tissue tables are apart in h: the largest |dh| over the steps both
    have (matched by step number) and |dh| at each run's last row."""
    h_a = a.set_index("step")["height"]
    h_b = b.set_index("step")["height"]
    common = h_a.index.intersection(h_b.index)
    dh = (h_a.loc[common] - h_b.loc[common]).abs()
    return {"steps_a": len(h_a), "steps_b": len(h_b), "h_a": float(h_a.iloc[-1]), "h_b": float(h_b.iloc[-1]),
            "dh_max": float(dh.max()) if len(dh) else float("nan"),
            "dh_end": abs(float(h_a.iloc[-1]) - float(h_b.iloc[-1]))}


def relax_cost(t: pd.DataFrame) -> tuple[float, int]:
    """Relaxation seconds and evaluations of a run, both Heun stages."""
    return analysis.relax_seconds(t), analysis.relax_evaluations(t)


@functools.cache
def _profile_module():
    """benchmarks/profile.py, loaded by path (the standard library has a module named profile)."""
    spec = importlib.util.spec_from_file_location("benchmark_profile", ROOT / "benchmarks" / "profile.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def scene_for(rings: int, eta: float, seed: int, overrides: dict) -> dict:
    """The paper scene at ``rings`` with ``eta``, ``seed`` and the arm's overrides, validated."""
    from simulator.scene import _merge, validate

    base = _profile_module().paper_scene(rings, eta=eta).data
    return validate(_merge(base, {**overrides, "seed": seed}), "kernel_spread arm").data


def run_one(scene: dict, out: Path, coretype: str | None) -> pd.DataFrame:
    """Run ``scene`` into ``out`` in a child process with one thread (and ``coretype``)."""
    path = out.with_suffix(".json")
    path.write_text(json.dumps(scene))
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    p = subprocess.run([sys.executable, "-m", "simulator", "run", str(path), "--out", str(out)],
                       env=env, cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        tail = p.stderr.strip().splitlines()[-1:] or [""]
        raise RuntimeError(f"run {out.name} under {coretype or 'default'} kernels failed (rc {p.returncode}): {tail[0]}")
    return pd.read_parquet(out / "tissue.parquet")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rings", type=int, default=10)
    ap.add_argument("--eta", type=float, default=8.0)
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--arm", nargs="+", action="append", metavar=("NAME", "KEY=VALUE"),
                    help="an arm's name and its scene settings; repeat for more arms")
    a = ap.parse_args(argv)
    try:
        arms = {arm[0]: parse_arm(arm[1:]) for arm in (a.arm or [["default"]])}
        for name, over in arms.items():
            scene_for(a.rings, a.eta, a.seeds[0], over)   # bad settings fail here, before any run
    except ValueError as exc:
        print(f"kernel_spread: {exc}", file=sys.stderr)
        return 2
    print(f"L = {a.rings}, eta {a.eta:g}, seeds {a.seeds}; load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores; default kernels against {OTHER_CORETYPE}, one thread", flush=True)
    rows = []
    with tempfile.TemporaryDirectory(prefix="kernel_spread_") as tmp:
        for seed in a.seeds:
            for name, over in arms.items():
                scene = scene_for(a.rings, a.eta, seed, over)
                t0 = time.perf_counter()
                t_a = run_one(scene, Path(tmp) / f"{name}_s{seed}_default", None)
                wall = time.perf_counter() - t0
                t_b = run_one(scene, Path(tmp) / f"{name}_s{seed}_other", OTHER_CORETYPE)
                seconds, evaluations = relax_cost(t_a)
                row = {"arm": name, "seed": seed, "wall_seconds": wall, "relax_seconds": seconds,
                       "evaluations": evaluations, **compare(t_a, t_b), "load": os.getloadavg()[0]}
                rows.append(row)
                print(f"  {name:>12} seed {seed}: relax {seconds:.2f} s, {evaluations} evaluations, "
                      f"{row['steps_a']}/{row['steps_b']} steps, h {row['h_a']:.5f} / {row['h_b']:.5f}, "
                      f"|dh| max {row['dh_max']:.2e} end {row['dh_end']:.2e} (load {row['load']:.2f})", flush=True)
    d = pd.DataFrame(rows)
    print("\nper arm, mean (sd) over seeds:")
    for name, g in d.groupby("arm", sort=False):
        def ms(col, fmt):
            sd = g[col].std(ddof=1) if len(g) > 1 else float("nan")
            return f"{format(g[col].mean(), fmt)} ({format(sd, fmt)})"
        print(f"  {name:>12}: relax {ms('relax_seconds', '.2f')} s, evaluations {ms('evaluations', '.0f')}, "
              f"h {ms('h_a', '.4f')}, |dh| end {ms('dh_end', '.2e')}, |dh| max {ms('dh_max', '.2e')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
