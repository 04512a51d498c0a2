"""Mirror tiling of a compacted state (flow_large.py, porenet_bench.py).

A sphere touching a wall touches its image across it, so the tiling is a valid packing with the
sample's own pore geometry (its contact forces are not in equilibrium at the mirror planes)."""
import h5py
import numpy as np


def mirror_tiles(state, target):
    """Positions and radii of `state` mirrored across the upper wall of x, then y, then z, ...
    until they hold at least `target` spheres; also the tiled box (lo, hi) and the fine size
    (mm) that splits the state's gap-graded fractions (for generate --fine-below-mm)."""
    with h5py.File(state, "r") as f:
        pos, rad = f["particles/all/position"][()], f["particles/all/radius"][()]
        lo, hi = f["walls/lo"][()], f["walls/hi"][()]
    fine_mm = 1e3 * 0.5 * (rad.min() + rad.max())  # the gap of a gap-graded sample
    P, R = pos.copy(), rad.copy()
    axis = 0
    while len(R) < target:
        h = hi[axis]
        Q = P.copy()
        Q[:, axis] = 2 * h - Q[:, axis]
        P, R = np.vstack([P, Q]), np.concatenate([R, R])
        hi = hi.copy()
        hi[axis] = 2 * h - lo[axis]
        axis = (axis + 1) % 3
    return P, R, lo, hi, fine_mm
