"""Clearance of a mallet-tip path from the tubes, frame and occluders (the operator's 'look')."""

from __future__ import annotations

import mujoco
import numpy as np


def segment_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance (m) of `point` (3,) from the segment a-b."""
    ab = b - a
    u = float(np.clip(np.dot(point - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + u * ab)))


def _box_distance(point: np.ndarray, centre: np.ndarray, rotation: np.ndarray, half: np.ndarray) -> float:
    local = rotation.T @ (point - centre)
    outside = np.maximum(np.abs(local) - half, 0.0)
    return float(np.linalg.norm(outside))


class Obstacles:
    """Snapshot of collidable geoms (tubes, frame, occluders) in world coordinates."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData):
        self.items: list[tuple[str, int, str, tuple]] = []  # (role, index, shape, params)
        for gid in range(model.ngeom):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, gid) or ""
            centre = data.geom_xpos[gid].copy()
            rot = data.geom_xmat[gid].reshape(3, 3).copy()
            size = model.geom_size[gid]
            if name.startswith("tube") and name[4:].isdigit():
                role, index = "tube", int(name[4:])
            elif name.startswith("occluder"):
                role, index = "occluder", int(name[8:])
            elif name in ("crossbar", "post_left", "post_right"):
                role, index = "frame", -1
            else:
                continue
            if model.geom_type[gid] == mujoco.mjtGeom.mjGEOM_BOX:
                self.items.append((role, index, "box", (centre, rot, size.copy())))
            else:  # cylinder along local z
                axis = rot[:, 2] * size[1]
                self.items.append((role, index, "segment", (centre - axis, centre + axis, float(size[0]))))

    def clearance(self, point: np.ndarray, tip_radius: float, ignore_tube: int | None = None) -> float:
        """Smallest gap (m) between a tip sphere at `point` and any obstacle (negative = overlap)."""
        best = np.inf
        for role, index, shape, params in self.items:
            if role == "tube" and index == ignore_tube:
                continue
            if shape == "box":
                gap = _box_distance(point, *params) - tip_radius
            else:
                a, b, radius = params
                gap = segment_distance(point, a, b) - radius - tip_radius
            best = min(best, gap)
        return best
