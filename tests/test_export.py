"""Export of run folders: VTK XML PolyData + PVD (ParaView) and PLY (MorphoGraphX), read back.

The ``.vtp`` files are read back with the small XML parser below (meshio 5.3 reads no
``.vtp``); the ``.ply`` files with meshio. Coordinates, polygons and every exported cell
value must match the Parquet tables of the run to 1e-12.
"""
from __future__ import annotations

import base64
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pandas as pd
import pytest

from simulator.__main__ import main
from simulator.export import CELL_FIELDS, export_run
from simulator.run import simulate
from simulator.scene import validate

ROOT = Path(__file__).resolve().parents[1]
TOL = dict(rtol=1e-12, atol=1e-12)
TINY = {"lattice": {"rings": 3}, "primordium": {"axial": [0, 1]},
        "stop": {"area_total": None, "max_steps": 4}, "output": {"vertices_every": 2}}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return simulate(validate(TINY), tmp_path_factory.mktemp("export") / "run")


# ---------------------------------------------------------------------------------------
# What the Parquet tables say
# ---------------------------------------------------------------------------------------
def expected(run: Path, step: int):
    v = pd.read_parquet(run / "vertices.parquet")
    v = v[v["step"] == step].sort_values("vertex")
    f = pd.read_parquet(run / "faces.parquet")
    f = f[f["step"] == step].sort_values(["cell", "corner"])
    polys = [g["vertex"].to_numpy() for _, g in f.groupby("cell", sort=True)]
    c = pd.read_parquet(run / "cells.parquet")
    c = c[c["step"] == step].sort_values("cell").reset_index(drop=True)
    assert len(c) == len(polys)
    return v[["x", "y", "z"]].to_numpy(), v["fixed"].to_numpy(), polys, c


def check_cell_values(values: dict, c: pd.DataFrame, order=None):
    """``values[name]`` are per exported cell; ``order[i]`` is the cell id of exported cell i."""
    order = np.arange(len(c)) if order is None else np.asarray(order)
    for name, cols in CELL_FIELDS:
        ref = c[list(cols)].to_numpy()[order]
        got = np.asarray(values[name], dtype=float).reshape(len(order), -1)
        np.testing.assert_allclose(got, ref.reshape(len(order), -1), **TOL, err_msg=name)


# ---------------------------------------------------------------------------------------
# An independent reader of VTK XML PolyData (ascii / base64 binary, no compression)
# ---------------------------------------------------------------------------------------
_NP = {"Float64": "f8", "Float32": "f4", "Int64": "i8", "Int32": "i4", "Int8": "i1", "UInt8": "u1",
       "UInt32": "u4", "UInt64": "u8"}


def _array(el: ET.Element, order: str, header: str) -> np.ndarray:
    dt = np.dtype(order + _NP[el.get("type")])
    comps = int(el.get("NumberOfComponents", "1"))
    if el.get("format") == "ascii":
        a = np.array((el.text or "").split(), dtype=dt) if dt.kind != "f" else \
            np.array([float(t) for t in (el.text or "").split()], dtype=dt)
    else:
        assert el.get("format") == "binary"
        raw = base64.b64decode("".join((el.text or "").split()))
        hdr = np.dtype(order + _NP[header])
        n = int(np.frombuffer(raw[:hdr.itemsize], hdr)[0])
        assert n == len(raw) - hdr.itemsize, "the binary header must give the byte count"
        a = np.frombuffer(raw[hdr.itemsize:], dt)
    return a.reshape(-1, comps) if comps > 1 else a


def read_vtp(path: Path) -> dict:
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "PolyData"
    order = "<" if root.get("byte_order", "LittleEndian") == "LittleEndian" else ">"
    header = root.get("header_type", "UInt32")
    poly = root.find("PolyData")
    piece = poly.find("Piece")
    out = {"field": {}, "point": {}, "cell": {}}
    for sec, key in ((poly.find("FieldData"), "field"), (piece.find("PointData"), "point"),
                     (piece.find("CellData"), "cell")):
        if sec is not None:
            for el in sec.findall("DataArray"):
                out[key][el.get("Name")] = _array(el, order, header)
    out["points"] = _array(piece.find("Points/DataArray"), order, header)
    polys = {el.get("Name"): _array(el, order, header) for el in piece.findall("Polys/DataArray")}
    ends = polys["offsets"]
    starts = np.concatenate([[0], ends[:-1]])
    out["polygons"] = [polys["connectivity"][a:b] for a, b in zip(starts, ends)]
    assert int(piece.get("NumberOfPoints")) == len(out["points"])
    assert int(piece.get("NumberOfPolys")) == len(out["polygons"])
    return out


def read_ply(path: Path):
    """meshio's reading, flattened: points, polygons and face values in file order."""
    m = meshio.read(path)
    polys = [row for block in m.cells for row in block.data]
    vals = {k: np.concatenate(v) for k, v in m.cell_data.items()}
    for k, v in vals.items():
        assert len(v) == len(polys), k
    return m, polys, vals


# ---------------------------------------------------------------------------------------
# The tiny simulation, both formats
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("ascii_", [False, True], ids=["binary", "ascii"])
def test_vtp_matches_the_tables(run_dir, tmp_path, capsys, ascii_):
    out = tmp_path / "vtp"
    code = main(["export", str(run_dir), "--format", "vtp", "--out", str(out)] + (["--ascii"] if ascii_ else []))
    assert code == 0, capsys.readouterr().err
    steps = sorted(pd.read_parquet(run_dir / "vertices.parquet")["step"].unique())
    assert steps == [0, 2, 4]
    pvd = ET.parse(out / "tissue.pvd").getroot()
    assert pvd.get("type") == "Collection"
    times = pd.read_parquet(run_dir / "tissue.parquet").set_index("step")["time"]
    entries = [(float(d.get("timestep")), d.get("file")) for d in pvd.iter("DataSet")]
    assert entries == [(times[s], f"tissue_{s:06d}.vtp") for s in steps]   # growth time, not the step
    assert any(times[s] != s for s in steps)   # the case tells time from step
    for s, name in zip(steps, [e[1] for e in entries]):
        d = read_vtp(out / name)
        X, fixed, polys, c = expected(run_dir, s)
        np.testing.assert_allclose(d["points"], X, **TOL)
        assert len(d["polygons"]) == len(polys)
        for got, ref in zip(d["polygons"], polys):
            np.testing.assert_array_equal(got, ref)
        np.testing.assert_array_equal(d["point"]["fixed"].astype(bool), fixed)
        assert d["cell"]["stress_axis"].shape == (len(polys), 3)
        check_cell_values(d["cell"], c)
        np.testing.assert_array_equal(d["cell"]["cell"], np.arange(len(polys)))
        assert int(d["field"]["step"][0]) == s and float(d["field"]["time"][0]) == times[s]
    assert "3 step(s)" in capsys.readouterr().out


def test_ply_matches_the_tables_through_meshio(run_dir, tmp_path, capsys):
    out = tmp_path / "ply"
    assert main(["export", str(run_dir), "--format", "ply", "--out", str(out)]) == 0
    files = sorted(out.iterdir())
    assert [f.name for f in files] == [f"tissue_{s:06d}.ply" for s in (0, 2, 4)]   # no .pvd for ply
    for f in files:
        s = int(f.stem.split("_")[1])
        m, got_polys, vals = read_ply(f)
        X, fixed, polys, c = expected(run_dir, s)
        np.testing.assert_allclose(m.points, X, **TOL)
        np.testing.assert_array_equal(m.point_data["fixed"].astype(bool), fixed)
        order = vals["cell"].astype(int)
        assert sorted(order) == list(range(len(polys)))
        for cid, p in zip(order, got_polys):
            np.testing.assert_array_equal(p, polys[cid])
        np.testing.assert_array_equal(vals["label"], order + 1)   # MorphoGraphX labels from 1
        vals["stress_axis"] = np.stack([vals[f"stress_axis_{a}"] for a in "xyz"], axis=1)
        check_cell_values(vals, c, order)


def test_one_step_and_a_step_that_is_not_saved(run_dir, tmp_path, capsys):
    out = tmp_path / "one"
    assert main(["export", str(run_dir), "--format", "vtp", "--step", "2", "--out", str(out)]) == 0
    assert [f.name for f in out.iterdir()] == ["tissue_000002.vtp"]
    X, _, polys, c = expected(run_dir, 2)
    d = read_vtp(out / "tissue_000002.vtp")
    np.testing.assert_allclose(d["points"], X, **TOL)
    check_cell_values(d["cell"], c)
    capsys.readouterr()
    bad = tmp_path / "bad"
    assert main(["export", str(run_dir), "--format", "ply", "--step", "3", "--out", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: step 3 is not saved") and "0, 2, 4" in err[0]
    assert not bad.exists()


def test_default_output_folder_and_the_real_cli(run_dir):
    res = subprocess.run([sys.executable, "-m", "simulator", "export", str(run_dir), "--format", "ply",
                          "--step", "4"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert (run_dir / "export" / "tissue_000004.ply").is_file()
    assert not list((run_dir / "export").glob(".*.tmp"))


@pytest.mark.parametrize("case", ["missing", "running", "not_parquet"])
def test_unexportable_folders_are_refused(tmp_path, capsys, case):
    run = tmp_path / "run"
    if case != "missing":
        run.mkdir()
        (run / "run.json").write_text('{"status": "running"}')
    if case == "not_parquet":
        for t in ("vertices", "faces", "cells", "tissue"):
            (run / f"{t}.parquet").write_bytes(b"PAR1 truncated")
    assert main(["export", str(run), "--format", "vtp", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:"), err
    assert {"missing": "does not exist", "running": "status: running",
            "not_parquet": "not a readable Parquet"}[case] in err[0]
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------------------
# Polygons of mixed sizes, interleaved (a run folder written by hand)
# ---------------------------------------------------------------------------------------
@pytest.fixture()
def mixed_run(tmp_path):
    from conftest import uv_sphere

    X, topo = uv_sphere(5, 7)                      # triangles at the poles, quads between
    polys = topo.polygons()
    rng = np.random.default_rng(3)
    perm = rng.permutation(len(polys))              # interleave the sizes
    polys = [list(polys[i]) for i in perm]
    run = tmp_path / "mixed"
    run.mkdir()
    rows_v, rows_f, rows_c = [], [], []
    for step in (0, 5):
        Xs = X * (1 + 0.1 * step) + rng.normal(scale=1e-3, size=X.shape)
        rows_v.append(pd.DataFrame({"step": step, "vertex": np.arange(len(X)), "x": Xs[:, 0], "y": Xs[:, 1],
                                    "z": Xs[:, 2], "fixed": Xs[:, 2] < -0.9}))
        for cid, p in enumerate(polys):
            rows_f.append(pd.DataFrame({"step": step, "cell": cid, "corner": np.arange(len(p)), "vertex": p,
                                        "region": np.int8(cid % 3)}))
        n = len(polys)
        cols = {"step": np.full(n, step), "cell": np.arange(n), "region": (np.arange(n) % 3).astype(np.int8)}
        for _, cs in CELL_FIELDS:
            for col in cs:
                cols.setdefault(col, rng.normal(size=n) * 10.0 ** rng.integers(-20, 20, size=n))
        cols["perimeter"] = rng.random(n)                 # a column that is not exported
        rows_c.append(pd.DataFrame(cols).sample(frac=1, random_state=step))   # rows in any order
    pd.concat(rows_v).to_parquet(run / "vertices.parquet")
    pd.concat(rows_f).sample(frac=1, random_state=1).to_parquet(run / "faces.parquet")
    pd.concat(rows_c).to_parquet(run / "cells.parquet")
    pd.DataFrame({"step": np.arange(6), "time": 0.5 * np.arange(6)}).to_parquet(run / "tissue.parquet")
    return run


def test_mixed_polygon_sizes_both_formats(mixed_run, tmp_path):
    export_run(mixed_run, "vtp", out=tmp_path / "v")
    export_run(mixed_run, "ply", out=tmp_path / "p")
    for s in (0, 5):
        X, fixed, polys, c = expected(mixed_run, s)
        assert {len(p) for p in polys} == {3, 4}
        d = read_vtp(tmp_path / "v" / f"tissue_{s:06d}.vtp")
        np.testing.assert_allclose(d["points"], X, **TOL)
        assert [list(p) for p in d["polygons"]] == [list(p) for p in polys]
        check_cell_values(d["cell"], c)
        assert float(d["field"]["time"][0]) == 0.5 * s
        m, got, vals = read_ply(tmp_path / "p" / f"tissue_{s:06d}.ply")
        assert [b.type for b in m.cells] == ["triangle", "quad"]     # one block per size
        order = vals["cell"].astype(int)
        assert [list(p) for p in got] == [list(polys[i]) for i in order]
        vals["stress_axis"] = np.stack([vals[f"stress_axis_{a}"] for a in "xyz"], axis=1)
        check_cell_values(vals, c, order)
        np.testing.assert_allclose(m.points, X, **TOL)
        np.testing.assert_array_equal(m.point_data["fixed"].astype(bool), fixed)
