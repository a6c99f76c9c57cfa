"""Cell-list neighbour search (numpy, no Python loop over particles): the near pairs of Model I's
bridge count and the reference kernel's contacts.

Space is cut into cubic cells at least as wide as the largest contact reach (2 r_max + skin),
so any pair that can touch lies in the same or an adjacent cell. Particles are sorted by cell;
for each of the 27 cell offsets the members of the neighbouring cell are found by binary search
on the sorted cell keys. Pairs are returned once (i < j).
"""

from __future__ import annotations

import numpy as np

OFFSETS = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)])


def _ragged_arange(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of arange(s, s + c) for every (s, c), without a Python loop."""
    nz = counts > 0
    s, c = starts[nz], counts[nz]
    if len(c) == 0:
        return np.empty(0, dtype=np.int64)
    steps = np.ones(int(c.sum()), dtype=np.int64)
    steps[0] = s[0]
    steps[np.cumsum(c)[:-1]] = s[1:] - (s[:-1] + c[:-1] - 1)   # jump to the next run's start
    return np.cumsum(steps)


def candidate_pairs(position: np.ndarray, radius: np.ndarray, skin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i < j) whose surfaces are closer than ``skin`` (overlapping ones included)."""
    n = len(radius)
    if n < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    cell = 2.0 * float(radius.max()) + skin
    c = np.floor((position - position.min(axis=0)) / cell).astype(np.int64)
    dims = c.max(axis=0) + 3                               # room for the -1/+1 neighbours
    c += 1
    key = (c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    firsts, lasts = [], []
    for off in OFFSETS:
        nkey = ((c[:, 0] + off[0]) * dims[1] + c[:, 1] + off[1]) * dims[2] + c[:, 2] + off[2]
        lo = np.searchsorted(sorted_key, nkey, side="left")
        hi = np.searchsorted(sorted_key, nkey, side="right")
        counts = hi - lo
        firsts.append(np.repeat(np.arange(n), counts))
        lasts.append(order[_ragged_arange(lo, counts)])
    i, j = np.concatenate(firsts), np.concatenate(lasts)
    keep = i < j
    i, j = i[keep], j[keep]
    d = np.linalg.norm(position[i] - position[j], axis=1)
    near = d < radius[i] + radius[j] + skin
    return i[near], j[near]


def brute_force_pairs(position: np.ndarray, radius: np.ndarray, skin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The same pairs by testing all N(N-1)/2 of them (the check of candidate_pairs)."""
    i, j = np.triu_indices(len(radius), k=1)
    d = np.linalg.norm(position[i] - position[j], axis=1)
    near = d < radius[i] + radius[j] + skin
    return i[near], j[near]
