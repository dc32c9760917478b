"""Which code produced an output: the package version, the git commit and whether the tree was dirty.

:func:`provenance` works from any folder and for any way the package is used:

1. The package runs from a git checkout (``python -m simulator`` in the repository, or an
   editable install): the commit is asked of git at the package's own location, and the
   tree is *dirty* when a tracked file differs from that commit (untracked files do not
   count). The checkout must really hold this very file, so that a package installed into
   a virtual environment that happens to sit inside some git work tree does not report that
   tree's commit.
2. The package was installed with ``pip install .``: the build recorded the commit and the
   dirty flag of the source tree in ``_build_info.json`` next to this module (see
   ``setup.py``).
3. Neither: the commit is ``"unknown"`` and ``dirty`` is ``None``.

Every output carries it (:func:`output_provenance`): the Parquet writers of
:mod:`simulator.io` put it into the file's schema metadata, and :func:`simulator.io.write_csv`
writes it beside the CSV as ``<file>.provenance.json``. A process that writes outputs of a
pipeline names what they derive from once, with :func:`set_output_context` (the workflow
scripts pass the hash of the Snakemake configuration, :func:`config_hash`, and the seeds
of the inputs they read, :func:`input_seeds`).
"""
from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import subprocess
from pathlib import Path

from . import __version__

#: written by the build (``setup.py``) into the installed package
BUILD_INFO = "_build_info.json"
UNKNOWN = "unknown"


def _git(args: list[str], cwd: Path) -> str | None:
    """Output of ``git <args>`` run in ``cwd``, or None if git is missing or fails."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("GIT_")}
    try:
        r = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=20, env=env)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def git_state(where: str | Path) -> tuple[str, bool] | None:
    """Commit and dirty flag of the git work tree holding ``where``, or None.

    Parameters
    ----------
    where : path
        A file or folder inside the work tree.

    Returns
    -------
    (commit, dirty) : (str, bool) or None
        The full 40-hex commit of ``HEAD`` and whether a tracked file differs from it;
        None when ``where`` is not in a git work tree or git is not available.
    """
    where = Path(where)
    folder = where if where.is_dir() else where.parent
    commit = _git(["rev-parse", "--verify", "HEAD"], folder)
    if not commit:
        return None
    status = _git(["status", "--porcelain", "--untracked-files=no"], folder)
    return commit, bool(status) if status is not None else True


def _checkout_state() -> tuple[str, bool] | None:
    """Git state of the checkout this module runs from, if it runs from one."""
    here = Path(__file__).resolve()
    top = _git(["rev-parse", "--show-toplevel"], here.parent)
    if not top:
        return None
    mine = Path(top) / "simulator" / here.name
    try:
        if not mine.is_file() or not os.path.samefile(mine, here):
            return None
    except OSError:
        return None
    if _git(["ls-files", "--error-unmatch", f"simulator/{here.name}"], Path(top)) is None:
        return None   # the file is not tracked there: not this project's checkout
    return git_state(top)


def _build_state() -> tuple[str, bool | None] | None:
    path = Path(__file__).with_name(BUILD_INFO)
    try:
        info = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    commit = info.get("commit")
    if not isinstance(commit, str) or not commit or commit == UNKNOWN:
        return None
    dirty = info.get("dirty")
    return commit, dirty if isinstance(dirty, bool) else None


def provenance() -> dict:
    """Version, commit and dirty flag of the running package.

    Returns
    -------
    dict
        ``version`` (str, :data:`simulator.__version__`), ``commit`` (40-hex str or
        ``"unknown"``), ``dirty`` (bool, or None when unknown) and ``source``: ``"git"``
        (asked of the checkout the package runs from), ``"build"`` (recorded when it was
        installed) or ``"unknown"``.
    """
    state, source = _checkout_state(), "git"
    if state is None:
        state, source = _build_state(), "build"
    if state is None:
        return {"version": __version__, "commit": UNKNOWN, "dirty": None, "source": UNKNOWN}
    return {"version": __version__, "commit": state[0], "dirty": state[1], "source": source}


def version_text(prog: str = "plantdev") -> str:
    """One line for ``--version``: ``plantdev 0.1.0 (commit <hash>, dirty)``."""
    p = provenance()
    if p["commit"] == UNKNOWN:
        return f"{prog} {p['version']} (commit unknown)"
    return f"{prog} {p['version']} (commit {p['commit']}{', dirty' if p['dirty'] else ''})"


class VersionAction(argparse.Action):
    """``--version``: print :func:`version_text` and exit; git is asked only when it is used."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print the version and the git commit, then exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())   # on stdout, like argparse's own version action
        parser.exit()


# ---------------------------------------------------------------------------------------
# Provenance of outputs
# ---------------------------------------------------------------------------------------
_CONTEXT: dict = {}
_CACHED: dict | None = None


def config_hash(config: dict) -> str:
    """The identity of a configuration: SHA-256 of its canonical JSON (sorted keys).

    Parameters
    ----------
    config : dict
        A configuration, e.g. ``snakemake.config`` (values that are not JSON are written
        as their ``str``).

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def input_seeds(files) -> list[int]:
    """The seeds behind the input files, sorted: for a file with a provenance sidecar
    (``<file>.provenance.json``, :func:`simulator.io.write_csv`) its ``seeds``, otherwise the
    seed of the run folder holding it (its ``run.json`` scene).

    Parameters
    ----------
    files : iterable of path
        Files read (``summary.parquet`` of run folders, CSV files of the pipeline ...);
        files with neither are skipped.
    """
    seeds, seen = set(), set()
    for f in files:
        f = Path(f)
        side = Path(f"{f}.provenance.json")
        try:
            if side.is_file():
                seeds.update(int(s) for s in json.loads(side.read_text()).get("seeds") or [])
                continue
            if f.parent in seen:
                continue
            seen.add(f.parent)
            seeds.add(int(json.loads(json.loads((f.parent / "run.json").read_text())["scene"])["seed"]))
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            continue
    return sorted(seeds)


def set_output_context(config: dict | None = None, *, inputs=None, seeds=None, **extra) -> None:
    """Name, for every output this process writes from now on, what it derives from.

    Parameters
    ----------
    config : dict, optional
        The configuration (``snakemake.config``): its :func:`config_hash` is recorded.
    inputs : iterable of path, optional
        Files of the run folders read: their seeds (:func:`input_seeds`) are recorded.
    seeds : list of int, optional
        The seeds, if not taken from ``inputs``.
    **extra
        Further keys (JSON values) to record, e.g. ``scene_hash``.
    """
    _CONTEXT.clear()
    if config is not None:
        _CONTEXT["config_hash"] = config_hash(config)
    if seeds is None and inputs is not None:
        seeds = input_seeds(inputs)
    if seeds is not None:
        _CONTEXT["seeds"] = [int(s) for s in seeds]
    _CONTEXT.update(extra)


def _code_state() -> dict:
    """:func:`provenance`, asked once per process (every output of a process shares it)."""
    global _CACHED
    if _CACHED is None:
        _CACHED = provenance()
    return dict(_CACHED)


def output_provenance(**extra) -> dict:
    """What an output carries: ``version``, ``commit``, ``dirty``, ``config_hash`` (None
    outside a pipeline), ``seeds`` (a list; empty when unknown), ``written_at`` (UTC, ISO
    8601) and whatever :func:`set_output_context` and ``extra`` add.

    Returns
    -------
    dict
        JSON-serialisable.
    """
    p = _code_state()
    out = {"version": p["version"], "commit": p["commit"], "dirty": p["dirty"], "config_hash": None,
           "seeds": []}
    out.update(_CONTEXT)
    out.update({k: v for k, v in extra.items() if v is not None})
    out["written_at"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    return out


#: the keys :func:`output_provenance` gives every output
PROVENANCE_KEYS = ("version", "commit", "dirty", "config_hash", "seeds", "written_at")


def parquet_metadata(prov: dict) -> dict[bytes, bytes]:
    """:func:`output_provenance` as Parquet schema metadata: one key each, strings as they
    are, other values as JSON (``dirty``: ``true``/``false``/``null``; ``seeds``: a list)."""
    return {k.encode(): (v if isinstance(v, str) else json.dumps(v)).encode() for k, v in prov.items()}
