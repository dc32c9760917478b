"""Build hook: record the git commit of the source tree in the installed package.

All metadata is in ``pyproject.toml``; this file only adds a ``build_py`` step that writes
``simulator/_build_info.json`` (commit and dirty flag, or ``"unknown"`` outside a git
checkout) into the build, so that ``plantdev --version`` names the commit it was installed
from (see ``simulator/provenance.py``).
"""
import json
import os
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py


def _git(*args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("GIT_")}
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        r = subprocess.run(["git", *args], cwd=here, capture_output=True, text=True, timeout=30, env=env)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


class BuildPyWithCommit(build_py):
    def run(self):
        super().run()
        commit = _git("rev-parse", "--verify", "HEAD")
        status = _git("status", "--porcelain", "--untracked-files=no") if commit else None
        info = {"commit": commit or "unknown",
                "dirty": (bool(status) if status is not None else None) if commit else None}
        target = os.path.join(self.build_lib, "simulator", "_build_info.json")
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "w") as f:
            json.dump(info, f)


setup(cmdclass={"build_py": BuildPyWithCommit})
