"""Polygon meshes from Wavefront OBJ files, checked before any measurement.

Only ``v`` and ``f`` records matter (``f 1/2/3 ...`` and negative indices are accepted);
other records are ignored. A mesh is refused, with one message naming the line or the
face, when it has no faces, a non-numeric or non-finite coordinate, a face with fewer than
three vertices or an index out of range, a repeated vertex in a face, a degenerate
(zero-area) face, an edge shared by more than two faces (non-manifold) or two faces that
run along an edge in the same direction (inconsistent orientation).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .tissue import Topology

MAX_VERTICES = 5_000_000


class MeshError(ValueError):
    """A mesh file that cannot be measured; the message says where and why."""


def read_obj(path: str | Path) -> tuple[np.ndarray, Topology]:
    """Read an OBJ polygon mesh.

    Returns
    -------
    vertices : ndarray (n, 3)
    topology : Topology
    """
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"mesh file {str(path)!r} does not exist")
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise MeshError(f"{path}: not a text OBJ file") from None
    verts, faces, face_lines = [], [], []
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] == "v":
            if len(parts) < 4:
                raise MeshError(f"{path}:{lineno}: a vertex needs x y z, got {line.strip()!r}")
            try:
                xyz = [float(p) for p in parts[1:4]]
            except ValueError:
                raise MeshError(f"{path}:{lineno}: non-numeric vertex coordinate in {line.strip()!r}") from None
            if not all(np.isfinite(xyz)) or max(abs(v) for v in xyz) > 1e100:
                raise MeshError(f"{path}:{lineno}: vertex coordinate is not finite or beyond 1e100 in "
                                f"{line.strip()!r}")
            verts.append(xyz)
            if len(verts) > MAX_VERTICES:
                raise MeshError(f"{path}: more than {MAX_VERTICES} vertices")
        elif parts[0] == "f":
            idx = []
            for p in parts[1:]:
                try:
                    i = int(p.split("/")[0])
                except ValueError:
                    raise MeshError(f"{path}:{lineno}: non-numeric face index {p!r}") from None
                idx.append(i - 1 if i > 0 else len(verts) + i)
            faces.append(idx)
            face_lines.append(lineno)
    if not faces:
        raise MeshError(f"{path}: the mesh has no faces")
    X = np.asarray(verts, dtype=float).reshape(-1, 3)
    n = len(X)
    for f, lineno in zip(faces, face_lines):
        if len(f) < 3:
            raise MeshError(f"{path}:{lineno}: a face needs at least 3 vertices, got {len(f)}")
        if min(f) < 0 or max(f) >= n:
            raise MeshError(f"{path}:{lineno}: face index out of range (the file has {n} vertices)")
        if len(set(f)) != len(f):
            raise MeshError(f"{path}:{lineno}: face repeats a vertex")
    topo = Topology.from_polygons(faces, n)
    _check_manifold(topo, face_lines, path)
    N = 0.5 * topo.cell_sum(np.cross(X[topo.fan_a], X[topo.fan_b]))
    area = np.linalg.norm(N, axis=1)
    scale = max(float(np.ptp(X, axis=0).max()), 1e-300) ** 2
    bad = np.nonzero(area <= 1e-14 * scale)[0]
    if len(bad):
        raise MeshError(f"{path}:{face_lines[bad[0]]}: face {bad[0] + 1} is degenerate (zero area)")
    return X, topo


def _check_manifold(topo: Topology, face_lines, path) -> None:
    directed = np.stack([topo.fan_a, topo.fan_b], axis=1)
    _, dcount = np.unique(directed, axis=0, return_counts=True)
    uniq, ucount = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    if np.any(ucount > 2):
        e = uniq[np.argmax(ucount)]
        raise MeshError(f"{path}: non-manifold mesh: the edge {e[0] + 1}-{e[1] + 1} is shared by "
                        f"{ucount.max()} faces (at most 2 allowed)")
    if np.any(dcount > 1):
        seen = {}
        for t, (a, b) in enumerate(directed):
            if (a, b) in seen:
                f1, f2 = topo.fan_cell[seen[(a, b)]], topo.fan_cell[t]
                raise MeshError(f"{path}:{face_lines[f2]}: faces {f1 + 1} and {f2 + 1} are oriented "
                                f"inconsistently (both run along edge {a + 1}->{b + 1})")
            seen[(a, b)] = t


def write_obj(path: str | Path, X: np.ndarray, topo: Topology) -> None:
    """Write a polygon mesh as OBJ (1-based indices)."""
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in X]
    lines += ["f " + " ".join(str(i + 1) for i in p) for p in topo.polygons()]
    Path(path).write_text("\n".join(lines) + "\n")
