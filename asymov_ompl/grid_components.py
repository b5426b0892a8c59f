"""Connected components of a boolean grid: the one algorithm both conservative-grid proofs share
(the planner's, geometry/separation.py, and the checker's, checker/clearance.py); it knows nothing
of the world.
"""
from __future__ import annotations

import numpy as np


def components(free: np.ndarray) -> np.ndarray:
    """8-connected components of the True cells: labels 0, 1, ... (-1 where False).

    Union-find over the runs of each row (a run meets a run of the next row when their column
    ranges, widened by one for the diagonals, overlap): fast in Python for any grid with few
    runs per row."""
    runs: list[tuple[int, int, int]] = []  # (row, first column, last column + 1)
    by_row: list[list[int]] = []
    padded = np.zeros((free.shape[0], free.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = free
    steps = np.diff(padded, axis=1)
    for iy in range(free.shape[0]):
        starts, ends = np.flatnonzero(steps[iy] == 1), np.flatnonzero(steps[iy] == -1)
        by_row.append(list(range(len(runs), len(runs) + len(starts))))
        runs += [(iy, int(s), int(e)) for s, e in zip(starts, ends)]
    parent = list(range(len(runs)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for iy in range(1, free.shape[0]):
        for i in by_row[iy]:
            _, s, e = runs[i]
            for j in by_row[iy - 1]:
                _, s2, e2 = runs[j]
                if s2 <= e and e2 >= s:  # columns s-1 .. e overlap s2 .. e2-1
                    parent[root(i)] = root(j)
    labels = np.full(free.shape, -1, dtype=np.int32)
    ids: dict[int, int] = {}
    for i, (iy, s, e) in enumerate(runs):
        labels[iy, s:e] = ids.setdefault(root(i), len(ids))
    return labels
