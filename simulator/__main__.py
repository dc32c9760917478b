"""Command line: ``python -m simulator {run,measure} ...`` (``--help`` on each)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_run(args) -> int:
    from .run import simulate
    from .scene import load_scene

    scene = load_scene(args.scene)
    progress = False if args.quiet else None
    out = simulate(scene, args.out, resume=args.resume, progress=progress)
    print(f"run complete: {out}")
    return 0


def _cmd_measure(args) -> int:
    import numpy as np

    from . import geometry, io, measure
    from .obj import read_obj

    X, topo = read_obj(args.mesh)
    geo = measure.cell_geometry(X, topo, args.mixed_area)
    C, _ = geometry.centroids(X, topo)
    V = geometry.volume(X, C, topo)
    cols = {
        "cell": np.arange(topo.n_cells, dtype=np.int64),
        "sides": topo.sides.astype(np.int64),
        "area": geo.area, "perimeter": geo.perimeter,
        "roundness": geometry.roundness(geo.area, geo.perimeter),
        "M_trace": geo.shape_eigs.sum(axis=1),
        "M_det": geo.shape_eigs[:, 0] * geo.shape_eigs[:, 1],
        "mean_curvature": geo.mean_curvature,
        "gaussian_curvature": geo.gaussian_curvature,
    }
    meta = {b"source": str(args.mesh).encode(), b"volume": repr(V).encode(),
            b"mixed_area": args.mixed_area.encode()}
    io.write_table(Path(args.out), cols, meta)
    print(f"{topo.n_cells} cells, total area {geo.area.sum():.6g}, enclosed volume {V:.6g} -> {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m simulator",
                                description="3D vertex model of shoot apical meristem growth.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one scene into a run folder",
                       description="Grow the tissue of a scene YAML and write Parquet tables into --out.")
    r.add_argument("scene", help="scene YAML file (see config/scenes/)")
    r.add_argument("--out", required=True, help="run folder to create")
    r.add_argument("--resume", action="store_true", help="continue an interrupted run from its checkpoint")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)
    m = sub.add_parser("measure", help="measure the cells of any polygon mesh (OBJ)",
                       description="Per-cell area, perimeter, roundness, tr and det of the shape matrix, "
                                   "mean and Gaussian curvature (mean over the cell's vertices and "
                                   "centroid), and the enclosed volume (cone from the origin).")
    m.add_argument("mesh", help="polygon mesh in Wavefront OBJ, faces counter-clockwise seen from outside")
    m.add_argument("--out", required=True, help="Parquet file to write")
    m.add_argument("--mixed-area", default="meyer", choices=["meyer", "barycentric"],
                   help="node areas for the curvature (default: meyer)")
    m.set_defaults(func=_cmd_measure)
    return p


def main(argv=None) -> int:
    from .io import RunFolderBusy
    from .obj import MeshError
    from .run import SimulationError
    from .scene import SceneError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, MeshError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RunFolderBusy as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    except SimulationError as e:
        print(f"simulation stopped: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted; resume with --resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
