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
"""
from __future__ import annotations

import argparse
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
