"""Reading run folders for plotting: summaries, cell tables and tissue shapes."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

from .. import analysis


@dataclass
class RunData:
    """One run folder, read lazily."""

    folder: Path
    _cells: pd.DataFrame | None = field(default=None, repr=False)

    @cached_property
    def status(self) -> dict:
        p = self.folder / "run.json"
        return json.loads(p.read_text()) if p.exists() else {"status": "unknown", "message": ""}

    @cached_property
    def scene(self) -> dict:
        if "scene" in self.status:
            return json.loads(self.status["scene"])
        from ..io import read_scene_metadata

        return read_scene_metadata(self.folder / "tissue.parquet")

    @property
    def eta(self) -> float:
        return float(self.scene["growth"]["eta"])

    @property
    def seed(self) -> int:
        return int(self.scene["seed"])

    @property
    def rates(self) -> tuple[float, float]:
        g = self.scene["growth"]
        return float(g["kappa_f"]), float(g["kappa_s"])

    @property
    def stopped_early(self) -> bool:
        return self.status.get("status") == "stopped"

    @cached_property
    def summary(self) -> pd.DataFrame:
        p = self.folder / "summary.parquet"
        if p.exists():
            return pd.read_parquet(p)
        return analysis.run_summary(pd.read_parquet(self.folder / "tissue.parquet"), self.cells)

    @property
    def cells(self) -> pd.DataFrame:
        if self._cells is None:
            self._cells = pd.read_parquet(self.folder / "cells.parquet")
        return self._cells

    @cached_property
    def shape_steps(self) -> np.ndarray:
        v = pd.read_parquet(self.folder / "vertices.parquet", columns=["step"])
        return np.unique(v["step"].to_numpy())

    def step_at_area(self, area: float) -> int:
        """The recorded shape step whose tissue area is closest to ``area``."""
        s = self.summary.set_index("step")["area_total"]
        steps = self.shape_steps
        return int(steps[np.argmin(np.abs(s.loc[steps].to_numpy() - area))])

    def mesh(self, step: int):
        """Vertices (n, 3), cell polygons (list of index arrays) and regions at a step."""
        v = pd.read_parquet(self.folder / "vertices.parquet", filters=[("step", "==", step)])
        f = pd.read_parquet(self.folder / "faces.parquet", filters=[("step", "==", step)])
        X = v.sort_values("vertex")[["x", "y", "z"]].to_numpy()
        f = f.sort_values(["cell", "corner"])
        cells = f["cell"].to_numpy()
        bounds = np.r_[0, np.nonzero(np.diff(cells))[0] + 1, len(cells)]
        verts = f["vertex"].to_numpy()
        polys = [verts[bounds[i]:bounds[i + 1]] for i in range(len(bounds) - 1)]
        region = f.groupby("cell")["region"].first().to_numpy()
        return X, polys, region

    def cells_at(self, step: int) -> pd.DataFrame:
        return self.cells[self.cells["step"] == step].sort_values("cell")


def load_runs(files: list[str]) -> list[RunData]:
    """One RunData per distinct run folder among ``files``, in order."""
    seen, out = set(), []
    for f in files:
        d = Path(f).parent
        if d not in seen:
            seen.add(d)
            out.append(RunData(d))
    return out
