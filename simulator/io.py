"""Run folders: Parquet tables written atomically, checkpoints, a lock and a status file.

Layout of a run folder::

    run.json          status (running / complete / failed), message, scene, version
    tissue.parquet    one row per step        } written once, at the end, atomically
    cells.parquet     one row per cell per step}
    vertices.parquet  vertex positions at the steps the scene asks for
    faces.parquet     cell polygons (step, cell, corner, vertex) at the same steps
    parts/            chunks flushed while running (each file atomic) + checkpoint.npz

Every file is written to a temporary name in the same folder, fsynced and renamed, so a
killed run never leaves a truncated file. A run holds an exclusive ``flock`` on ``.lock``;
a second run on the same folder refuses to start, and the lock dies with its process.
"""
from __future__ import annotations

import fcntl
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from . import __version__

# Columns of tissue.parquet that hold wall times: the only ones two runs of one scene differ in.
TIMING_COLUMNS = ["seconds", "predictor_seconds"]

TABLES = ("tissue", "cells", "vertices", "faces")


class RunFolderBusy(RuntimeError):
    """Another process is writing this run folder."""


def _atomic_write(path: Path, write) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)   # mkstemp makes 0600; published files follow the umask
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def metadata(scene) -> dict[bytes, bytes]:
    """Parquet schema metadata: the scene, its seed and the package version."""
    return {b"scene": scene.to_json().encode(), b"seed": str(scene.seed).encode(),
            b"simulator_version": __version__.encode()}


def write_table(path: Path, columns: dict | pa.Table, meta: dict[bytes, bytes] | None = None) -> None:
    """Write a Parquet table atomically (zstd-compressed)."""
    table = columns if isinstance(columns, pa.Table) else pa.table(columns)
    if meta:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    _atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression="zstd"))


def write_frame(path: Path, frame, meta: dict[bytes, bytes] | None = None) -> None:
    """Write a pandas DataFrame as Parquet, atomically."""
    write_table(path, pa.Table.from_pandas(frame, preserve_index=False), meta)


def write_csv(path: Path, frame, **kw) -> None:
    """Write a pandas DataFrame as CSV, atomically (floats with 10 significant digits)."""
    _atomic_write(path, lambda tmp: frame.to_csv(tmp, index=False, float_format="%.10g", **kw))


def write_text(path: Path, text: str) -> None:
    def w(tmp):
        with open(tmp, "w") as f:
            f.write(text)
    _atomic_write(path, w)


def write_json(path: Path, data: dict) -> None:
    def w(tmp):
        with open(tmp, "w") as f:
            json.dump(data, f, indent=1, sort_keys=True, default=float)
    _atomic_write(path, w)


def write_npz(path: Path, **arrays) -> None:
    def w(tmp):
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
    _atomic_write(path, w)


def read_scene_metadata(path: Path) -> dict:
    """The scene stored in a Parquet file's schema metadata."""
    md = pq.read_schema(path).metadata or {}
    return json.loads(md[b"scene"].decode())


class RunLock:
    """Exclusive advisory lock on a run folder (released when the process dies)."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.fd = None

    def __enter__(self):
        self.folder.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.folder / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self.fd)
            self.fd = None
            raise RunFolderBusy(f"run folder {str(self.folder)!r} is being written by another process") from None
        os.ftruncate(self.fd, 0)
        os.write(self.fd, str(os.getpid()).encode())
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


class PartWriter:
    """Buffers rows and flushes them as numbered Parquet chunks under ``parts/``."""

    def __init__(self, folder: Path, meta: dict[bytes, bytes]):
        self.parts = Path(folder) / "parts"
        self.parts.mkdir(parents=True, exist_ok=True)
        self.meta = meta
        self.buffers: dict[str, list[dict]] = {t: [] for t in TABLES}

    def add(self, table: str, columns: dict) -> None:
        self.buffers[table].append(columns)

    def flush(self, step: int) -> None:
        for name, chunks in self.buffers.items():
            if not chunks:
                continue
            cols = {k: np.concatenate([np.atleast_1d(c[k]) for c in chunks]) for k in chunks[0]}
            write_table(self.parts / f"{name}-{step:08d}.parquet", cols, self.meta)
            self.buffers[name] = []

    def drop_after(self, step: int) -> None:
        """Remove chunks written after ``step`` (a resumed run rewrites them)."""
        for f in self.parts.glob("*.parquet"):
            if int(f.stem.rsplit("-", 1)[1]) > step:
                f.unlink()

    def consolidate(self, folder: Path) -> None:
        """Concatenate the chunks into the final tables, then remove them."""
        for name in TABLES:
            files = sorted(self.parts.glob(f"{name}-*.parquet"))
            if not files:
                continue
            table = pa.concat_tables([pq.read_table(f) for f in files])
            write_table(Path(folder) / f"{name}.parquet", table, self.meta)
        for f in self.parts.glob("*"):
            f.unlink()
        self.parts.rmdir()
