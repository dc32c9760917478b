"""fig_realTissue: the real MorphoGraphX meristem (read in place from the shared data folder)
next to a simulated dome; the plotted distributions are the ones in the data file."""
from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from simulator.plots import figure_function  # noqa: E402
from simulator.plots.data import RunData  # noqa: E402
from simulator.plots.real import real_cells, realTissue  # noqa: E402
from simulator.run import simulate  # noqa: E402
from simulator.scene import validate  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared/data/morphographx"
MESHES = [DATA / "mesh_meristem_full_T0.ply", DATA / "mesh_meristem_full_T12h.ply"]
pytestmark = pytest.mark.skipif(not all(p.is_file() for p in MESHES),
                                reason=f"the real meristem meshes are not at {DATA}")
KF, KS, ETA = 0.5, 0.1, 8.0
SCENE = {"lattice": {"rings": 3}, "primordium": {"axial": [0, 1]},
         "growth": {"kappa_f": KF, "kappa_s": KS, "eta": ETA},
         "stop": {"area_total": None, "area_ratio": 1.08, "max_steps": 200}, "output": {"vertices_every": 1}}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("real") / "run"
    simulate(validate(SCENE), out, progress=False)
    return RunData(out)


def test_real_cells_leave_out_the_border():
    d = real_cells(MESHES[0])
    assert not d["border"].any()
    assert len(d) == 299 and int(d["cells_total"].iloc[0]) == 376   # 77 of the 376 cells touch the border
    assert np.median(d["area_norm"]) == pytest.approx(1.0)
    assert ((d["roundness"] > 0) & (d["roundness"] <= 1)).all()
    assert ((d["shape_anisotropy"] >= 0) & (d["shape_anisotropy"] < 1)).all()


def test_figure_is_registered_and_plots_its_data(run):
    assert figure_function("realTissue") is realTissue
    area0 = float(run.summary["area_total"].iloc[0])
    params = {"figures": {"area_start": area0, "area_stop": 1.08 * area0, "feedback_eta": ETA},
              "grids": {"eta_sweep": {"rates": {"rg4.8": [KF, KS]}}},
              "real_tissue": {"meshes": [str(p) for p in MESHES]}}
    fig, data = realTissue({"eta_rg4.8": [run]}, params)
    groups = list(dict.fromkeys(data["group"]))
    assert groups[:2] == ["real mesh_meristem_full_T0", "real mesh_meristem_full_T12h"]
    assert len(groups) == 4 and all(g.startswith("simulated A_T") for g in groups[2:])
    sim = data[data["source"] == "simulated"]
    assert set(sim["step"]) == {0, run.step_at_area(1.08 * area0)} and 0 < sim["step"].max()
    # every group: area normalised by its own median, an ECDF that ends at 1
    for g, d in data.groupby("group"):
        assert np.median(d["area_norm"]) == pytest.approx(1.0)
        for col in ("area_norm", "roundness", "shape_anisotropy"):
            assert d[f"ecdf_{col}"].max() == pytest.approx(1.0)
    # each panel draws one step curve per group, from exactly the data's values
    for ax, col in zip(fig.axes[:3], ("area_norm", "roundness", "shape_anisotropy")):
        lines = ax.get_lines()
        assert len(lines) == 4
        for line, g in zip(lines, groups):
            v = np.sort(data.loc[data["group"] == g, col].to_numpy())
            assert np.allclose(np.unique(line.get_xdata()), np.unique(v))
        assert "dimensionless" in ax.get_xlabel()


@pytest.mark.filterwarnings("ignore:fig_realTissue")
def test_missing_meshes_draw_the_dome_alone_and_say_so(run, tmp_path, monkeypatch):
    """A clone without the shared data folder still builds the figure (CI clones do)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("PLANTDEV_REAL_TISSUE", raising=False)
    area0 = float(run.summary["area_total"].iloc[0])
    params = {"figures": {"area_start": area0, "area_stop": 1.08 * area0, "feedback_eta": ETA},
              "grids": {"eta_sweep": {"rates": {"rg4.8": [KF, KS]}}},
              "real_tissue": {"meshes": ["no/such/mesh.ply"]}}
    with pytest.warns(UserWarning, match="real meshes not found"):
        fig, data = realTissue({"eta_rg4.8": [run]}, params)
    assert set(data["source"]) == {"simulated"}
    assert any("mesh.ply" in t.get_text() for ax in fig.axes for t in ax.texts)
    # with the folder named by the environment variable, the same entry is found
    monkeypatch.setenv("PLANTDEV_REAL_TISSUE", str(DATA))
    params["real_tissue"]["meshes"] = ["elsewhere/" + MESHES[0].name]
    fig, data = realTissue({"eta_rg4.8": [run]}, params)
    assert "real" in set(data["source"])
