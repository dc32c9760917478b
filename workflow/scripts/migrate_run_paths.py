"""Move old flat run folders into the Hive-style layout of the pipeline.

    python workflow/scripts/migrate_run_paths.py results/runs/paper [--dry-run]
        [--logs logs] [--benchmarks results/benchmarks/simulate/paper]

Before, every run folder was one directory ``key~value_key~value_..._seed~N``; now it is one
``key=value`` directory per parameter (workflow/rules/common.smk)::

    variant~fixed-base_kappa_f~0.5_kappa_s~0.1_eta~8.0_mu_b~0.1_lam~0.0_division~0_seed~1
    -> variant=fixed-base/kappa_f=0.5/kappa_s=0.1/eta=8.0/mu_b=0.1/lam=0.0/division=0/seed=1

Every old run folder of RUNS_DIR (``<results>/runs/<scene>``) is moved (renamed, contents
untouched), with its job logs ``<logs>/{simulate,summarise}/<scene>/<old>.log`` and its
benchmark ``<results>/benchmarks/simulate/<scene>/<old>.tsv`` where they exist. Folders
already in the new layout are left alone. Nothing is moved at all if a name is neither old
nor new style, or if a target exists (never overwritten): each is named on one line, exit
status 2. ``--dry-run`` prints the moves without making them. Run it from the workflow's
folder (``--logs`` is relative to it). The runs' scenes are unchanged (their name keeps the
flat form), so Snakemake takes the moved runs as done: check with ``snakemake -n``.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
from pathlib import Path

PARAMS = ["variant", "kappa_f", "kappa_s", "eta", "mu_b", "lam", "division", "seed"]   # simulator.layout.PARAMS (this script stands alone)
LOG_RULES = ("simulate", "summarise")   # the rules whose job logs are named after the run
OLD_NAME = re.compile("_".join(f"{k}~(?P<{k}>[^_/~=]+)" for k in PARAMS))


def new_path(old_name: str) -> str | None:
    """The Hive-style path (``key=value/...``) of an old run folder name, or None if the
    name is not one (``key~value`` in PARAMS order, joined by ``_``)."""
    m = OLD_NAME.fullmatch(old_name)
    return None if m is None else "/".join(f"{k}={m.group(k)}" for k in PARAMS)


def is_new_style(name: str) -> bool:
    """True for the first level of the new layout (``variant=...``)."""
    return name.startswith(f"{PARAMS[0]}=") and "/" not in name


def plan(runs_dir: Path, logs: Path, benchmarks: Path) -> tuple[list[tuple[Path, Path]], list[str], int]:
    """The moves of a migration and what refuses it.

    Parameters
    ----------
    runs_dir : Path
        ``<results>/runs/<scene>``.
    logs, benchmarks : Path
        The workflow's log folder and the simulate rule's benchmark folder of the scene.

    Returns
    -------
    moves : list of (source, target)
        Run folders first, then their logs and benchmarks (only those that exist).
    refusals : list of str
        One line per unknown name and per existing target; the migration is refused if any.
    kept : int
        Entries already in the new layout.
    """
    scene = runs_dir.name
    moves, refusals, kept = [], [], 0
    for entry in sorted(runs_dir.iterdir()):
        if entry.name.startswith(".") or (entry.is_dir() and is_new_style(entry.name)):
            kept += not entry.name.startswith(".")
            continue
        target = new_path(entry.name) if entry.is_dir() else None
        if target is None:
            refusals.append(f"refused: {entry} is not a run folder named "
                            f"{'_'.join(k + '~VALUE' for k in PARAMS)} nor {PARAMS[0]}=VALUE/...")
            continue
        moves.append((entry, runs_dir / target))
        moves += [(f, f.parent / f"{target}.log") for f in
                  (logs / rule / scene / f"{entry.name}.log" for rule in LOG_RULES) if f.is_file()]
        bench = benchmarks / f"{entry.name}.tsv"
        if bench.is_file():
            moves.append((bench, benchmarks / f"{target}.tsv"))
    refusals += [f"refused: {dst} exists (it would be overwritten by {src})" for src, dst in moves
                 if os.path.lexists(dst)]
    return moves, refusals, kept


def move(src: Path, dst: Path) -> None:
    """Move one file or folder to a target that must not exist (its parents are created)."""
    if os.path.lexists(dst):
        raise FileExistsError(f"{dst} exists (it would be overwritten by {src})")
    dst.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(src), str(dst))


def migrate(runs_dir: Path, logs: Path, benchmarks: Path, dry_run: bool = False, out=sys.stdout) -> int:
    """Migrate one scene's runs; prints every move; returns the exit status (0, or 2 if refused).

    Parameters
    ----------
    runs_dir, logs, benchmarks : Path
        As for :func:`plan`.
    dry_run : bool
        Print the moves only.
    out : file
        Where the moves and the summary are printed (refusals go to stderr).
    """
    if not runs_dir.is_dir():
        print(f"refused: {runs_dir} is not a folder", file=sys.stderr)
        return 2
    moves, refusals, kept = plan(runs_dir, logs, benchmarks)
    if refusals:
        for line in refusals:
            print(line, file=sys.stderr)
        print(f"nothing moved ({len(refusals)} refusal(s))", file=sys.stderr)
        return 2
    for src, dst in moves:
        if not dry_run:
            move(src, dst)
        print(f"{'would move' if dry_run else 'moved'} {src} -> {dst}", file=out)
    runs = sum(src.parent == runs_dir for src, _ in moves)
    print(f"{runs} run folder(s) and {len(moves) - runs} log/benchmark file(s) "
          f"{'to move' if dry_run else 'moved'}; {kept} already in the key=value layout", file=out)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs_dir", type=Path, help="the scene's runs folder, e.g. results/runs/paper")
    ap.add_argument("--dry-run", action="store_true", help="print the moves, move nothing")
    ap.add_argument("--logs", type=Path, default=Path("logs"), help="the workflow's log folder (default: logs)")
    ap.add_argument("--benchmarks", type=Path, default=None,
                    help="the simulate rule's benchmarks of the scene (default: <results>/benchmarks/simulate/<scene>)")
    a = ap.parse_args(argv)
    runs_dir = a.runs_dir
    benchmarks = a.benchmarks or runs_dir.parent.parent / "benchmarks" / "simulate" / runs_dir.name
    return migrate(runs_dir, a.logs, benchmarks, a.dry_run)


if __name__ == "__main__":
    sys.exit(main())
