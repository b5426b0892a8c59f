"""Roadmaps saved beside the scene, keyed by a digest of everything that shaped them.

A file is `<dir>/<roadmap-name>-<digest[:16]>.npz` and also stores the full digest; a file that
is unreadable, malformed or made for another digest is ignored with a warning, never trusted.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .roadmap import Roadmap
from .spaces import ConfigSpace
from ..scene.model import RoadmapSettings

log = logging.getLogger(__name__)
FORMAT = 1


def _canonical(x):
    """Plain JSON data for dataclasses, objects with a signature() (Footprint, ConfigSpace),
    tuples, numpy values, paths; floats kept exact (JSON writes their repr)."""
    if hasattr(x, "signature") and callable(x.signature):
        return {"__type__": type(x).__name__, **_canonical(x.signature())}
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"__type__": type(x).__name__,
                **{f.name: _canonical(getattr(x, f.name)) for f in dataclasses.fields(x)}}
    if isinstance(x, dict):
        return {str(k): _canonical(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_canonical(v) for v in x]
    if isinstance(x, np.ndarray):
        return _canonical(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return repr(x)
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"cannot put {type(x).__name__} in a roadmap digest")


def digest(*parts) -> str:
    """sha256 of a canonical JSON of the parts (footprint shapes, obstacles, workspace, space,
    settings, seed, ...): any change to what shaped a roadmap changes its key."""
    text = json.dumps([FORMAT, _canonical(list(parts))], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def cache_path(directory: str | Path, name: str, key: str) -> Path:
    return Path(directory) / f"{re.sub(r'[^A-Za-z0-9_.+-]', '_', name)}-{key[:16]}.npz"


def save(roadmap: Roadmap, directory: str | Path, key: str) -> Path:
    """Write the roadmap's graph atomically (a reader never sees half a file)."""
    path = cache_path(directory, roadmap.name, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, digest=np.array(key), name=np.array(roadmap.name), format=np.array(FORMAT),
                     **roadmap.to_arrays())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path


def load(directory: str | Path, name: str, key: str, space: ConfigSpace, valid: Callable[..., bool],
         settings: RoadmapSettings) -> Roadmap | None:
    """The cached roadmap for `key`, or None (missing, corrupt or mismatched: warned, ignored)."""
    arrays = load_arrays(directory, name, key, space)
    return None if arrays is None else Roadmap.from_arrays(name, space, valid, settings, **arrays)


def load_arrays(directory: str | Path, name: str, key: str, space: ConfigSpace) -> dict | None:
    """The cached graph for `key` as `Roadmap.to_arrays` gives it, or None (missing, corrupt or
    mismatched: warned, ignored)."""
    def read(z):
        states, edges, lengths = z["states"], z["edges"], z["lengths"]
        _check(states, edges, lengths, space.dim)
        return {"states": states, "edges": edges, "lengths": lengths}

    return _read(cache_path(directory, name, key), name, key, FORMAT, "roadmap", read)


def _read(path: Path, name: str, key: str, fmt: int, what: str, read: Callable):
    """`read(npz)` of the cache file if it was written for (name, key, format), else None: a file
    missing, unreadable, malformed or made for something else is a cache miss (warned)."""
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if int(z["format"]) != fmt or str(z["digest"]) != key or str(z["name"]) != name:
                raise ValueError(f"made for another {what} or format")
            return read(z)
    except Exception as e:  # noqa: BLE001 - whatever is wrong with the file, it is a cache miss
        log.warning("ignoring %s cache %s: %s", what, path, e)
        return None


def _check(states: np.ndarray, edges: np.ndarray, lengths: np.ndarray, dim: int) -> None:
    n = len(states)
    if states.ndim != 2 or states.shape[1] != dim or not np.isfinite(states).all():
        raise ValueError("bad states")
    ordered = states[np.lexsort(states.T[::-1])] if n else states  # equal rows end up side by side
    if n > 1 and (ordered[1:] == ordered[:-1]).all(axis=1).any():
        raise ValueError("duplicate states")
    if edges.ndim != 2 or edges.shape[1] != 2 or edges.dtype.kind not in "iu":
        raise ValueError("bad edges")
    if len(edges) and (edges.min() < 0 or edges.max() >= n or (edges[:, 0] == edges[:, 1]).any()):
        raise ValueError("edge to a missing node")
    if lengths.shape != edges.shape or not np.isfinite(lengths).all() or (lengths < 0).any():
        raise ValueError("bad edge lengths")


# --- an arm's grasp configurations (inverse kinematics: seconds per run, the same every time) ---

GRASPS_FORMAT = 1


def save_grasps(directory: str | Path, name: str, key: str, sites: list[str], grasps: list[list],
                approaches: list[list], rng_after: dict) -> Path:
    """Write an arm's grasps of one object (per site, each with its approach or None) and the
    state the random generator was left in, atomically."""
    path = cache_path(directory, name, key)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [q for qs in grasps for q in qs]
    pre = [[math.nan] * len(q) if p is None else p for ps, qs in zip(approaches, grasps) for p, q in zip(ps, qs)]
    dim = len(rows[0]) if rows else 0
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, digest=np.array(key), name=np.array(name), format=np.array(GRASPS_FORMAT),
                     sites=np.array(sites, dtype=str), counts=np.array([len(qs) for qs in grasps], dtype=np.int64),
                     grasps=np.array(rows, dtype=float).reshape(len(rows), dim),  # (none at all: 0 x 0)
                     approaches=np.array(pre, dtype=float).reshape(len(pre), dim),
                     rng=np.array(json.dumps(rng_after)))
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path


def load_grasps(directory: str | Path, name: str, key: str, sites: list[str]):
    """(grasps, approaches, rng state) as `save_grasps` took them, or None (missing, corrupt or
    mismatched: warned, ignored)."""
    def read(z):
        if [str(s) for s in z["sites"]] != list(sites):
            raise ValueError("other sites")
        counts, rows, pre = z["counts"], z["grasps"], z["approaches"]
        if counts.sum() != len(rows) or pre.shape != rows.shape or not np.isfinite(rows).all():
            raise ValueError("bad grasp arrays")
        return counts, rows, pre, json.loads(str(z["rng"]))

    got = _read(cache_path(directory, name, key), name, key, GRASPS_FORMAT, "grasp", read)
    if got is None:
        return None
    counts, rows, pre, state = got
    grasps, approaches, k = [], [], 0
    for n in counts.tolist():
        grasps.append([tuple(float(v) for v in q) for q in rows[k:k + n]])
        approaches.append([None if np.isnan(p).any() else tuple(float(v) for v in p) for p in pre[k:k + n]])
        k += n
    return grasps, approaches, state
