"""Every script in benchmarks/ runs in its smoke mode and prints (or writes) what it measures.

One test per script runs it in a subprocess with the arguments of :data:`SMOKE` (the smallest
run that goes through its code) and checks the exit code and the numbers its report is made
of: a broken code path fails here instead of when someone next needs the benchmark.
:func:`test_every_benchmark_script_has_a_smoke_test` fails when a script is added without one.
"""
from __future__ import annotations

import csv
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"
OUT = BENCH / "out"
STAND_INS = ROOT / "tests" / "stand_ins"
PIPELINE_LOG = ROOT / "tests" / "data" / "pipeline_time"

# the smoke run of each script: one argument list per command it runs
SMOKE: dict[str, list[list[str]]] = {
    "authors_relaxation.py": [["capture", "{tmp}/steps.npz", "--steps", "2", "--rings", "3"],
                              ["run", "{tmp}/steps.npz", "--step", "2", "--out", "{tmp}/sbplx",
                               "--max-evaluations", "2000", "--every", "1000"],
                              ["report", "{tmp}/steps.npz", "{tmp}/sbplx", "--csv", "{tmp}/report.csv"]],
    "authors_whole_run.py": [["--smoke", "--out", "{tmp}/whole"]],
    "benchmark.py": [["--smoke"]],
    "factorisation.py": [["--rings", "3", "--repeat", "1", "--source", "exact"]],
    "kernel_spread.py": [["--rings", "3", "--seeds", "1", "2", "--arm", "smoke", "stop.max_steps=2"]],
    "minima.py": [["--smoke"]],
    "peer_tyssue.py": [["--smoke"]],
    "pipeline_time.py": [["--smoke"], ["--report", str(PIPELINE_LOG / "snakemake.log"),
                                       "--results", str(PIPELINE_LOG / "ci_run")]],
    "profile.py": [["--smoke"]],
    "replay.py": [["capture", "{tmp}/capture.npz", "--rings", "3", "--max-time", "12", "--every", "2"],
                  ["replay", "{tmp}/capture.npz", "--repeat", "2"]],
    "roundoff.py": [["--smoke"], ["--compare", "{tmp}/out", "{tmp}/ref"]],
    "run_inventory.py": [["--configfile", "config/ci.yaml", "--out", "{tmp}/runs.md"]],
    "size_series.py": [["--smoke"]],
    "timestep_check.py": [["--smoke"]],
}
# modules of benchmarks/ that only others import, with no command of their own: none today
# (profile.py's paper_scene is imported by four scripts, but profile.py is a script itself)
HELPERS: set[str] = set()

NUMBER = r"[-+]?(?:\d+\.?\d*(?:e[-+]?\d+)?|inf|nan)"


def run(script: str, index: int = 0, tmp: Path | None = None, env: dict | None = None) -> str:
    """Run command ``index`` of ``script``'s smoke entry; its stdout (exit code 0 asserted)."""
    args = [a.replace("{tmp}", str(tmp)) for a in SMOKE[script][index]]
    p = subprocess.run([sys.executable, str(BENCH / script), *args], cwd=ROOT, capture_output=True, text=True,
                       timeout=900, env={**os.environ, **(env or {})})
    assert p.returncode == 0, f"{script} {' '.join(args)} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return p.stdout


def stamps(*names: str) -> dict:
    """(mtime, size) of the normal-mode outputs in benchmarks/out/ (absent: None): a smoke run
    must leave them as they are."""
    out = {}
    for name in names:
        f = OUT / name
        out[name] = (f.stat().st_mtime_ns, f.stat().st_size) if f.exists() else None
    return out


def fresh(name: str) -> Path:
    """benchmarks/out/<name>, removed so that the run under test has to write it again."""
    f = OUT / name
    f.unlink(missing_ok=True)
    return f


def finite(*values) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def test_every_benchmark_script_has_a_smoke_test():
    scripts = {p.name for p in BENCH.glob("*.py")} - HELPERS
    assert scripts - set(SMOKE) == set(), "benchmark scripts without a smoke entry in SMOKE"
    assert set(SMOKE) - scripts == set(), "smoke entries of scripts that are gone"
    tests = {name for name, f in globals().items() if name.startswith("test_") and callable(f)}
    missing = {f"test_{Path(s).stem}_smoke" for s in SMOKE} - tests
    assert not missing, f"smoke entries without their test: {sorted(missing)}"


@pytest.mark.slow
def test_benchmark_smoke():
    before = stamps("benchmark.json")
    report = fresh("benchmark-smoke.json")
    out = run("benchmark.py")
    assert "1. SubPlex vs L-BFGS  L=4" in out
    # L-BFGS from the perturbed dome ends below SubPlex's 3-s energy: the equal-energy ratio is a number
    ratio = re.search(rf"ratio t_sbplx / t_lbfgs at equal energy: ({NUMBER})x .*to full convergence: ({NUMBER})x", out)
    assert ratio and float(ratio.group(1)) > 0 and float(ratio.group(2)) > 0, out
    assert re.search(r"^\s+L\s+N=6L\^2\s+steps\s+relax s/step", out, re.M)
    for L, n in ((5, 150), (10, 600)):
        assert re.search(rf"^\s+{L}\s+{n}\s+2/2\s+{NUMBER}", out, re.M), f"no growth row for L = {L}:\n{out}"
    assert re.search(rf"per unit of growth time at L=10: Euler dt=1 {NUMBER} s, Heun dt=8", out)
    assert re.search(rf"3\. Peak memory .* L=10: {NUMBER} MiB", out)
    assert re.search(rf"^\s+all terms\s+{NUMBER} ms", out, re.M)
    r = json.loads(report.read_text())
    assert {"environment", "subplex_vs_lbfgs", "growth", "memory", "lean", "total_seconds"} <= set(r)
    s = r["subplex_vs_lbfgs"]
    assert s["lbfgs_exact"]["converged"] and s["lbfgs_perturbed"]["converged"]
    assert finite(s["sbplx"]["seconds"], s["sbplx"]["energy"], s["lbfgs_perturbed"]["energy"], s["ratio_full_convergence"])
    # recorded L-BFGS evaluations: the start (about the unrelaxed dome's energy) is above SubPlex's end,
    # so the first one below it is not the first; without the recorder only relax's final evaluate is seen
    assert s["lbfgs_perturbed"]["to_sbplx_energy"]["evaluations"] > 1
    rows = r["growth"]["rows"]
    assert [row["rings"] for row in rows] == [5, 10] and all(row["steps_done"] == 2 for row in rows)
    assert all(finite(row["relax_seconds_per_step"], row["eval_seconds"]) and row["relax_seconds_per_step"] > 0
               for row in rows)
    assert r["growth"]["heun10"]["steps_done"] == 2 and r["growth"]["heun10"]["relax_seconds_per_time_unit"] > 0
    assert r["memory"]["peak_mib"] > 0 and all(finite(v) and v > 0 for v in r["lean"].values())
    assert stamps("benchmark.json") == before


def test_kernel_spread_smoke():
    out = run("kernel_spread.py")
    assert "default kernels against Sandybridge, one thread" in out
    for seed in (1, 2):
        m = re.search(rf"smoke seed {seed}: relax ({NUMBER}) s, (\d+) evaluations, 3/3 steps, h ({NUMBER}) / ({NUMBER}), "
                      rf"\|dh\| max ({NUMBER}) end ({NUMBER})", out)
        assert m, f"no run line for seed {seed}:\n{out}"
        seconds, evaluations, h_a, h_b, dh_max, dh_end = map(float, m.groups())
        assert seconds > 0 and evaluations > 0 and h_a > 0 and h_b > 0
        assert 0 <= dh_end <= dh_max   # both runs have all 3 steps: the end is one of them
    # two seeds: a spread, not nan
    m = re.search(rf"per arm, mean \(sd\) over seeds:\n\s+smoke: relax {NUMBER} \(({NUMBER})\) s, evaluations "
                  rf"{NUMBER} \(({NUMBER})\)", out)
    assert m and all(math.isfinite(float(v)) for v in m.groups()), out


def test_minima_smoke():
    before = stamps("minima.json")
    report = fresh("minima-smoke.json")
    out = run("minima.py")
    assert re.search(r"L =  3 \(19 cells\): \d+ negative modes", out), out
    m = re.search(r"paper scene, L = 3, eta 8: (\d+) relaxations of the time loop, (\d+) end at a saddle", out)
    assert m and int(m.group(1)) > 0, out
    r = json.loads(report.read_text())
    (dome,) = r["domes"]
    assert dome["rings"] == 3 and dome["cells"] == 19 and dome["relaxation_evaluations"] > 0
    assert finite(dome["lowest_start"], dome["lowest_end"], dome["energy_drop"])
    run_ = r["run"]
    assert run_["rings"] == 3 and run_["relaxations"] == int(m.group(1)) and run_["saddle_ends"] == int(m.group(2))
    assert finite(run_["lowest_end_min"], run_["hard_evaluation_share"])
    assert stamps("minima.json") == before


def test_peer_tyssue_smoke():
    # the stand-in (tests/stand_ins, not tyssue) goes through the child protocol: the meshes
    # written for the child, its JSON, the ratios; the skip without tyssue: tests/test_peer_tyssue.py
    before = stamps("peer_tyssue.json")
    report = fresh("peer_tyssue-smoke.json")
    path = os.pathsep.join(p for p in (str(STAND_INS), os.environ.get("PYTHONPATH", "")) if p)
    out = run("peer_tyssue.py", env={"PYTHONPATH": path, "TYSSUE_PYTHON": sys.executable})
    assert "tyssue 0+standin" in out and "tyssue skipped" not in out, out
    ratios = re.findall(rf"tyssue (on our mesh|planar_sheet_3d), \d+ cells, \d+ vertices: {NUMBER} ms \(\d+ repeats\): "
                        rf"tyssue/ours ({NUMBER})", out)
    assert [k for k, _ in ratios] == ["on our mesh", "planar_sheet_3d"] and all(float(v) > 0 for _, v in ratios)
    r = json.loads(report.read_text())
    assert r["tyssue"] == "0+standin" and r["tyssue_skipped"] is None
    (row,) = r["rows"]
    ours, dome = row["ours"], row["dome"]
    # our dome's mesh arrives whole in the child: cells, vertices, half-edges, free vertices
    assert (dome["cells"], dome["vertices"], dome["free_vertices"]) == (ours["cells"], ours["vertices"],
                                                                        ours["free_vertices"]) == (37, 96, 54)
    assert dome["half_edges"] == 6 * 37   # the L = 4 dome's cells are hexagons
    assert dome["ratio"] == pytest.approx(dome["seconds"] / ours["seconds"])
    assert row["planar"]["cells"] > 0 and row["planar"]["ratio"] > 0
    assert stamps("peer_tyssue.json") == before


def test_pipeline_time_smoke():
    # --smoke: a fresh clone of HEAD, one real snakemake job, the report from its log
    out = run("pipeline_time.py", 0)
    assert re.search(rf"^snakemake -j2 tab_simulationparameters: {NUMBER} s wall", out, re.M), out
    assert re.search(r"^job seconds: \d+ in 1 jobs", out, re.M), out
    assert re.search(r"^\s+tab_simulationparameters\s+1 jobs", out, re.M), out
    assert re.search(rf"the snakemake process itself: {NUMBER} CPU s", out), out
    # --report on a recorded CI-configuration log (tests/data/pipeline_time)
    out = run("pipeline_time.py", 1)
    log = (PIPELINE_LOG / "snakemake.log").read_text()
    assert f"job seconds: 288 in {log.count('Finished jobid:')} jobs" in out, out
    assert re.search(r"^\s+simulate\s+18 jobs\s+\d+ s", out, re.M) and re.search(r"^\s+verify_run\s+15 jobs", out, re.M)
    stats = pd.read_csv(PIPELINE_LOG / "ci_run/tables/run_statistics.csv")
    assert (f"simulations: {stats['relax_seconds'].sum():.0f} s relaxing of {stats['wall_seconds'].sum():.0f} s"
            in out), out
    verify = sum(float(t["seconds"].sum() + t["predictor_seconds"].sum())
                 for t in map(pd.read_parquet, (PIPELINE_LOG / "ci_run/verification").glob("**/tissue.parquet")))
    assert f"(verification runs {verify:.0f} s)" in out, out


def test_profile_smoke():
    before = stamps("profile.csv")
    report = fresh("profile-smoke.csv")
    out = run("profile.py")
    m = re.search(r"L = 3: (\d+) steps, [\d.]+ s under cProfile, (\d+) evaluations recorded", out)
    assert m and int(m.group(2)) > 0, out
    for phase in ("energy kernel", "sparse factorisation", "factor solves", "L-BFGS two-loop",
                  "L-BFGS line search and pair update"):
        c = re.search(rf"^  {re.escape(phase)}\s+[\d.]+ s\s+\d+ %, (\d+) calls", out, re.M)
        assert c and int(c.group(1)) > 0, f"phase {phase!r} not called:\n{out}"
    assert re.search(r"^  everything else\s+[\d.]+ s", out, re.M)
    assert re.search(r"profile_L3 \(19 cells, \d+ steps, [\d.]+ s of relaxation\)", out)
    assert re.search(r"evaluations per step: median \d+, p90 \d+, max \d+", out)
    (row,) = pd.read_csv(report).to_dict("records")
    assert row["run"] == "profile_L3" and row["cells"] == 19 and row["steps"] > 0
    assert finite(row["relax_seconds"], row["evaluations_median"], row["top10_time_share"]) and row["relax_seconds"] > 0
    assert stamps("profile.csv") == before


def test_replay_smoke(tmp_path):
    out = run("replay.py", 0, tmp_path)
    m = re.search(r"(\d+) relaxations saved to", out)
    assert m and int(m.group(1)) >= 2, out
    n = int(m.group(1))
    out = run("replay.py", 1, tmp_path)
    lines = re.findall(rf"^(none|hessian)\s+{n} relaxations, (\d+) evaluations, ({NUMBER}) s \(best of 2\), "
                       rf"{NUMBER} ms per evaluation, sha1 ([0-9a-f]{{16}})$", out, re.M)
    assert [k for k, *_ in lines] == ["none", "hessian"], out
    assert all(int(e) > 0 and float(s) > 0 for _, e, s, _ in lines)


def test_roundoff_smoke(tmp_path):
    out = run("roundoff.py", 0)
    assert "roundoff: 6 runs in" in out
    for mode in ("continuous", "quantised"):
        head = re.search(rf"rg4\.8_eta8_tol0\.005_A330 \[{mode}\] (\d+) steps, .* smallest margin to a grid point "
                         rf"({NUMBER}), smallest \|error/max_error - 1\| ({NUMBER})", out)
        assert head and int(head.group(1)) > 1 and math.isfinite(float(head.group(3))), out
        if mode == "quantised":   # the controller acts on this scene: proposals between grid points
            assert math.isfinite(float(head.group(2)))
    assert len(re.findall(r"perturbed (?:error   |vertices): dt sequence (?:identical|CHANGED)", out)) == 4
    changes = re.findall(r"max relative change  (.*)", out)
    assert len(changes) == 4
    for line in changes:
        values = re.findall(rf"(\S+) ({NUMBER})", line)
        assert [k for k, _ in values] == ["dt", "error", "h_grid", "A_T(t)", "h_final", "kappa_star_f", "r_g"]
        assert all(math.isfinite(float(v)) for _, v in values)
    assert re.search(rf"worst relative change of h .* continuous {NUMBER} .* quantised {NUMBER}", out)

    # --compare: a copy of the CI references with one r_g moved by 1e-9 and one verdict flipped
    # (edited as text: every other field stays as written)
    ref_data = ROOT / "tests" / "data" / "ci_reference"
    for name in ("ref", "out"):
        (tmp_path / name / "tables").mkdir(parents=True)
        for src, dst, column, edit in (("table_s2.csv", "tables/table_s2.csv", "r_g", lambda v: repr(float(v) * (1 + 1e-9))),
                                       ("claims.csv", "claims.csv", "pass", lambda v: str(v != "True"))):
            with open(ref_data / src, newline="") as f:
                rows = list(csv.reader(f))
            if name == "out":
                k = rows[0].index(column)
                rows[1][k] = edit(rows[1][k])
            with open(tmp_path / name / dst, "w", newline="") as f:
                csv.writer(f).writerows(rows)
    claims = pd.read_csv(ref_data / "claims.csv")
    out = run("roundoff.py", 1, tmp_path)
    assert "Table S2 r_g: max relative change 1.00e-09" in out, out
    assert "Table S2 kappa_star_f: max relative change 0.00e+00" in out
    assert len(re.findall(r"^  claim \d+: binding value", out, re.M)) == len(claims)
    assert re.search(r"^  claim 1: .*VERDICT CHANGED", out, re.M) and out.count("VERDICT CHANGED") == 1
    assert "verdicts changed: 1" in out


def test_size_series_smoke():
    normal = ("size_series.csv", "size_L3_laplace_auto/benchmark.json", "size_L4_laplace_auto/benchmark.json")
    before = stamps(*normal)
    table = fresh("size_series-smoke/size_series.csv")
    out = run("size_series.py")
    assert re.search(r"^L \| eta \| cells \| P scaling", out, re.M)
    for L, cells in ((3, 19), (4, 37)):
        assert re.search(rf"^{L} \| 8 \| {cells} \| laplace \| auto \| \w+ \| 2 \| ", out, re.M), out
    m = re.search(rf"L = \[3, 4\]: relaxation s per unit growth time ~ cells\^({NUMBER})", out)
    assert m and math.isfinite(float(m.group(1))), out
    rows = pd.read_csv(table)
    assert rows["rings"].tolist() == [3, 4] and rows["comparable"].all()
    assert (rows["relax_per_time"] > 0).all() and (rows["peak_mib"] > 0).all()
    for L in (3, 4):
        b = json.loads((OUT / "size_series-smoke" / f"size_L{L}_laplace_auto" / "benchmark.json").read_text())
        assert b["wall_seconds"] > 0 and b["peak_mib"] > 0
    assert stamps(*normal) == before


def test_timestep_check_smoke():
    out = run("timestep_check.py")
    rows = pd.DataFrame([json.loads(line) for line in out.splitlines() if line.startswith("{")])
    assert sorted(rows["case"].unique()) == ["euler_dt0.5", "euler_dt1", "heun_dt2", "heun_dt4", "heun_dt8"]
    assert rows["area_total"].nunique() == 2 and len(rows) == 10
    cols = ["height", "height_ref_euler", "height_ref_heun", "error_vs_euler_ref", "error_vs_heun_ref"]
    assert rows[cols].notna().all().all() and (rows["height"] > 0).all()
    # Richardson of the Euler pair (first order): 2 h(dt 1/2) - h(dt 1), at each area
    h = rows.pivot(index="area_total", columns="case", values="height")
    ref = rows.groupby("area_total")["height_ref_euler"].first()
    assert ref.to_numpy() == pytest.approx((2 * h["euler_dt0.5"] - h["euler_dt1"]).to_numpy(), rel=1e-12)


def test_run_inventory_smoke(tmp_path):
    """The CI configuration's dry run: every run is read by some output (exit 0), and the list
    names each run once with what reads it."""
    out = run("run_inventory.py", tmp=tmp_path)
    m = re.search(r"(\d+) runs, 0 unused", out)
    assert m and int(m.group(1)) > 10, out
    md = (tmp_path / "runs.md").read_text()
    rows = [line for line in md.splitlines() if line.startswith("| `results/ci/")]
    assert len(rows) == int(m.group(1)) and all("claims" in r or "verify" in r or "fig_" in r for r in rows)


def test_authors_relaxation_smoke(tmp_path):
    """Capture one growth step of a 3-ring dome, relax it with SubPlex (capped) and L-BFGS, and
    compare: every kept SubPlex point sits above the L-BFGS minimum, with a force above gtol."""
    assert "captured 1 relaxations" in run("authors_relaxation.py", 0, tmp_path)
    run("authors_relaxation.py", 1, tmp_path)
    run("authors_relaxation.py", 2, tmp_path)
    r = pd.read_csv(tmp_path / "report.csv")
    assert list(r["step"].unique()) == [2] and len(r) >= 2
    assert (r["sbplx_evaluations"] <= 2000).all() and (r["sbplx_grad_norm"] > 1e-5).all()
    assert (r["energy_gap"] > 0).all() and (r["displacement_max"] > 0).all()
    assert (r["locked_lbfgs"] >= 0).all() and (r["locked_sbplx"] >= 0).all()


def test_factorisation_smoke():
    """Every factorisation the benchmark compares solves the 3-ring dome's exact Hessian to round-off."""
    out = run("factorisation.py")
    assert re.search(r"L = 3: \d+ unknowns, \d+ nonzeros \(exact Hessian", out), out
    rows = re.findall(rf"^  (.+?)\s+analysis\s+({NUMBER}) ms\s+factor\s+({NUMBER}) ms\s+solve\s+({NUMBER}) ms\s+"
                      rf"residual ({NUMBER})$", out, re.M)
    assert any(name.startswith("CHOLMOD via cvxopt (supernodal)") for name, *_ in rows), out
    assert all(float(res) < 1e-8 for *_, res in rows), out



def test_authors_whole_run_smoke(tmp_path):
    out = run("authors_whole_run.py", tmp=tmp_path)
    # both arms ran every setting one step, and the three claims were applied to each arm
    for method in ("lbfgs", "sbplx"):
        for setting in ("rg4.8-eta0", "rg4.8-eta8", "rg9.6-eta0"):
            assert (tmp_path / "whole" / f"L3_euler_{method}_{setting}_s1" / "summary.parquet").exists()
        for claim in (4, 11, 17):
            assert re.search(rf"^\s*{method}\s+{claim}\s+(True|False)", out, re.M), f"no claim {claim} row for {method}:\n{out}"
    runs = pd.read_csv(tmp_path / "whole" / "report.csv")
    assert len(runs) == 6 and (runs["steps"] >= 1).all() and (runs["evaluations"] > 0).all()
    # the derivative-free arm needs far more evaluations for the same steps: the arms really differ
    ev = runs.pivot(index="setting", columns="method", values="evaluations")
    assert (ev["sbplx"] > 100 * ev["lbfgs"]).all(), runs
    # each SubPlex run paired step by step with its L-BFGS twin (the same first step: |dh| tiny but a number)
    paired = re.findall(rf"^\s*L3_euler_sbplx_(\S+)_s1\s+True\s+\d+\s+\d+\s+{NUMBER}\s+({NUMBER})", out, re.M)
    assert sorted(p[0] for p in paired) == sorted(ev.index) and all(0 <= float(p[1]) < 0.05 for p in paired), out
    drawn = pd.read_csv(tmp_path / "whole" / "whole.csv")
    assert (tmp_path / "whole" / "whole.png").stat().st_size > 0
    assert set(drawn["method"]) == {"lbfgs", "sbplx"} and set(drawn["setting"]) == set(ev.index)
