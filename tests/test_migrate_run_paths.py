"""workflow/scripts/migrate_run_paths.py: old flat run folders (key~value_...) into the
Hive-style key=value layout, with their logs and benchmarks; never overwriting a target."""
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from simulator import layout

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "workflow/scripts/migrate_run_paths.py"

_spec = importlib.util.spec_from_file_location("migrate_run_paths", SCRIPT)
migrate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(migrate)

RUNS = [dict(variant="fixed-base", kappa_f=0.5, kappa_s=0.1, eta=8.0, mu_b=0.1, lam=0.0, division=0, seed=1),
        dict(variant="none", kappa_f=0.5, kappa_s=0.1, eta=0.0, mu_b=0.1, lam=0.6666666667, division=1, seed=2)]


def old_name(v):
    return "_".join(f"{k}~{v[k]}" for k in migrate.PARAMS)


def new_path(v):
    return "/".join(f"{k}={v[k]}" for k in migrate.PARAMS)


@pytest.fixture
def tree(tmp_path):
    """An old-style workflow folder: two runs with their logs and one benchmark, and one
    run already in the new layout."""
    runs = tmp_path / "results/runs/paper"
    for v in RUNS:
        d = runs / old_name(v)
        (d / "parts").mkdir(parents=True)
        (d / "tissue.parquet").write_bytes(b"PAR1 " + old_name(v).encode())
        (d / ".plantdev-run").write_text("")
        for rule in ("simulate", "summarise"):
            log = tmp_path / "logs" / rule / "paper" / f"{old_name(v)}.log"
            log.parent.mkdir(parents=True, exist_ok=True)
            log.write_text(rule)
    bench = tmp_path / "results/benchmarks/simulate/paper" / f"{old_name(RUNS[0])}.tsv"
    bench.parent.mkdir(parents=True)
    bench.write_text("s\n1.0\n")
    done = runs / "variant=fixed-base/kappa_f=1.0/kappa_s=0.1/eta=0.0/mu_b=0.1/lam=0.0/division=0/seed=1"
    done.mkdir(parents=True)
    (done / "tissue.parquet").write_bytes(b"new")
    return tmp_path


def cli(cwd, *args):
    return subprocess.run([sys.executable, str(SCRIPT), "results/runs/paper", *args], cwd=cwd,
                          capture_output=True, text=True)


def listing(root):
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*"))


def test_the_script_knows_the_workflows_parameters():
    assert migrate.PARAMS == layout.PARAMS   # the script stands alone: its own copy
    assert "from simulator.layout import PARAMS" in (ROOT / "workflow/rules/common.smk").read_text()


def test_old_names_map_to_key_value_paths():
    for v in RUNS:
        assert migrate.new_path(old_name(v)) == new_path(v)
    for bad in ["seed~1", old_name(RUNS[0]) + "_x~1", old_name(RUNS[0]).replace("eta~8.0", "eta~8=0"),
                "kappa_f~0.5_" + old_name(RUNS[0])]:
        assert migrate.new_path(bad) is None


def test_dry_run_moves_nothing_then_the_run_moves_folders_logs_and_benchmarks(tree):
    before = listing(tree)
    res = cli(tree, "--dry-run")
    assert res.returncode == 0, res.stderr
    assert listing(tree) == before
    assert res.stdout.count("would move") == 2 + 4 + 1
    assert "2 run folder(s) and 5 log/benchmark file(s) to move; 1 already" in res.stdout

    res = cli(tree)
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("moved ") == 7
    runs = tree / "results/runs/paper"
    assert sorted(p.name for p in runs.iterdir()) == ["variant=fixed-base", "variant=none"]
    for v in RUNS:
        d = runs / new_path(v)
        assert (d / "tissue.parquet").read_bytes() == b"PAR1 " + old_name(v).encode()   # contents untouched
        assert (d / ".plantdev-run").is_file() and (d / "parts").is_dir()
        for rule in ("simulate", "summarise"):
            assert (tree / "logs" / rule / "paper" / f"{new_path(v)}.log").read_text() == rule
    assert (tree / "results/benchmarks/simulate/paper" / f"{new_path(RUNS[0])}.tsv").read_text() == "s\n1.0\n"
    assert not [p for p in tree.rglob("*~*")]

    res = cli(tree)   # once more: nothing left to do
    assert res.returncode == 0 and "0 run folder(s) and 0 log/benchmark file(s) moved; 2 already" in res.stdout


def test_an_unknown_name_is_refused_in_one_line_and_nothing_moves(tree):
    (tree / "results/runs/paper/my-notes").mkdir()
    before = listing(tree)
    res = cli(tree)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 2 and "my-notes" in lines[0] and lines[0].startswith("refused:")
    assert lines[1] == "nothing moved (1 refusal(s))"
    assert listing(tree) == before and res.stdout == ""


def test_an_existing_target_is_never_overwritten(tree):
    target = tree / "results/runs/paper" / new_path(RUNS[1])
    target.mkdir(parents=True)   # even an empty folder
    log = tree / "logs/simulate/paper" / f"{new_path(RUNS[0])}.log"
    log.parent.mkdir(parents=True)
    log.write_text("newer")
    before = listing(tree)
    res = cli(tree)
    assert res.returncode == 2
    assert res.stderr.count("exists") == 2
    assert f"results/runs/paper/{new_path(RUNS[1])} exists" in res.stderr
    assert f"logs/simulate/paper/{new_path(RUNS[0])}.log exists" in res.stderr
    assert listing(tree) == before and log.read_text() == "newer"


def test_move_refuses_a_target_that_appeared(tmp_path):
    (tmp_path / "a").write_text("a")
    (tmp_path / "b").write_text("b")
    with pytest.raises(FileExistsError):
        migrate.move(tmp_path / "a", tmp_path / "b")
    assert (tmp_path / "b").read_text() == "b"


def test_a_missing_folder_is_one_line(tmp_path):
    res = cli(tmp_path)
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0 and "is not a folder" in res.stderr
