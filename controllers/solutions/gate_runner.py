"""Find the gates of a buoy course with the lidar and run through them: the built-in solution of VRX's follow
the path.

The lidar's points (its scans, in its own frame) are placed in the world with the vessel's estimated pose
(GPS and IMU: :mod:`usv_mujoco.controllers.estimation`) and the lidar's mount; :class:`BuoyMap` gathers them
into buoys (each scan's points within ``CLUSTER`` of one another make one detection at their centroid; a
detection within ``MERGE`` of a known buoy moves that buoy's mean, else starts a new one). The lidar gives no
colours, so a gate is told by its shape: two buoys ``GATE_SPAN`` apart (neither part of a gate already run),
their line across the way to their midpoint (the bearing to the midpoint within ``SQUARE`` of the gate's
normal) and nothing else near that midpoint. :class:`GateRunner` takes the nearest such gate, crosses it along
its normal away from where the vessel is (a point ``LEAD`` before the midpoint, then one ``LEAD`` beyond), and
moves on to the next once past it. The course's gates are laid out away from the start, so that is the
direction VRX's rule scores (red to starboard).

Units SI; world ENU z-up; angles [rad]. Plain math on the readings: no MuJoCo, no true state.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BuoyMap", "GateRunner", "find_gate"]

#: a scan's points within this of a neighbour are one detection [m]; a detection within this of a buoy is it
CLUSTER = 1.0
MERGE = 1.5
#: most points clustered by the distances of every pair (n² of them), more by a k-d tree
PAIRWISE = 400
#: detections before a buoy counts
SEEN = 3
#: a gate's span [m] and how far its normal may be from the bearing to its midpoint [rad]
GATE_SPAN = (8.0, 30.0)
SQUARE = math.radians(35.0)
#: the lead points before and beyond a gate [m]; how far past its line a gate is done [m]
LEAD = 6.0
PAST = 2.0


def cluster_labels(points: np.ndarray, radius: float = CLUSTER) -> tuple[int, np.ndarray]:
    """(groups, each point's group) of the 2-D ``points`` joined by links no longer than ``radius`` (the
    connected components of the pairs at most that far apart), the groups numbered in the order of their first
    point. Up to :data:`PAIRWISE` points (a scan's few hits) by the distances of every pair, each point taking the
    smallest index it is linked to until none changes; beyond, by a k-d tree's pairs and a sparse graph."""
    n = len(points)
    if n == 0:
        return 0, np.zeros(0, dtype=np.int64)
    if n <= PAIRWISE:
        d = points[:, None, :] - points[None, :, :]
        near = np.einsum("ijk,ijk->ij", d, d) <= radius * radius
        labels = np.arange(n)
        while True:
            joined = np.where(near, labels[None, :], n).min(axis=1)
            joined = joined[joined]  # a point's smallest neighbour's smallest: the chains shorten fast
            if np.array_equal(joined, labels):
                break
            labels = joined
        roots, numbered = np.unique(labels, return_inverse=True)
        return len(roots), numbered.astype(np.int64)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    links = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, labels = connected_components(links, directed=False)
    return int(count), labels


def cluster(points: np.ndarray, radius: float = CLUSTER) -> list[np.ndarray]:
    """The centroids (x, y) of the groups of 2-D ``points`` (:func:`cluster_labels`)."""
    if len(points) == 0:
        return []
    count, labels = cluster_labels(points, radius)
    sums = np.zeros((count, 2))
    np.add.at(sums, labels, points)
    return list(sums / np.bincount(labels, minlength=count)[:, None])


class BuoyMap:
    """Buoys seen by the lidar, world ENU (module docstring)."""

    def __init__(self) -> None:
        self.positions: list[np.ndarray] = []
        self.counts: list[int] = []

    def add_scan(self, points_world: np.ndarray) -> None:
        """A scan's points (k, 2 or 3) in world axes [m]."""
        if len(points_world) == 0:
            return
        for c in cluster(np.asarray(points_world)[:, :2]):
            d = [float(np.hypot(*(p - c))) for p in self.positions]
            k = int(np.argmin(d)) if d else -1
            if k >= 0 and d[k] < MERGE:
                self.counts[k] += 1
                self.positions[k] += (c - self.positions[k]) / self.counts[k]
            else:
                self.positions.append(np.array(c, dtype=float))
                self.counts.append(1)

    def buoys(self) -> list[tuple[int, np.ndarray]]:
        """(index, position) of every buoy seen at least ``SEEN`` times."""
        return [(i, p) for i, (p, n) in enumerate(zip(self.positions, self.counts)) if n >= SEEN]


def find_gate(buoys, used: set[int], x: float, y: float):
    """The nearest gate (module docstring) from the vessel at (x, y): (its two buoys' indices, the midpoint, the
    unit normal pointing away from the vessel), or None."""
    here = np.array([x, y])
    best = None
    for a in range(len(buoys)):
        for b in range(a + 1, len(buoys)):
            (i, p), (j, q) = buoys[a], buoys[b]
            if i in used or j in used:
                continue
            span = float(np.hypot(*(p - q)))
            if not GATE_SPAN[0] <= span <= GATE_SPAN[1]:
                continue
            middle = (p + q) / 2
            normal = np.array([-(p - q)[1], (p - q)[0]]) / span
            ahead = middle - here
            distance = float(np.hypot(*ahead))
            if distance < 1e-6:
                continue
            if ahead @ normal < 0:
                normal = -normal
            if math.acos(min(1.0, ahead @ normal / distance)) > SQUARE:
                continue
            crowded = any(k not in (i, j) and np.hypot(*(r - middle)) < 0.3 * span for k, r in buoys)
            if crowded or (best is not None and distance >= best[0]):
                continue
            best = (distance, (i, j), middle, normal)
    return None if best is None else best[1:]


class GateRunner:
    """Run the gates the lidar finds (module docstring) with ``autopilot`` (its speed and heading loops).

    Args:
        autopilot: an :class:`~usv_mujoco.controllers.autopilot.Autopilot`.
        lidar: the lidar's spec (its ``name``, mount ``position`` and ``rpy``).
        speed: the speed through the course [m/s].
    """

    def __init__(self, autopilot, lidar, speed: float = 1.5) -> None:
        from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat

        self.autopilot, self.speed = autopilot, speed
        self.name = lidar.name
        self.mount_position = np.asarray(lidar.position, float)
        self.mount = quat_to_mat(euler_zyx_to_quat(*lidar.rpy))
        self.map = BuoyMap()
        self.used: set[int] = set()
        self.gate = None  # (buoys, middle, normal) being run
        self.beyond = False  # heading for the point beyond it
        self.passed = 0
        self._heard: float | None = None

    def _map_scan(self, scan, estimate) -> None:
        c, s = math.cos(estimate.yaw), math.sin(estimate.yaw)
        yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # level: roll and pitch are small
        body = scan.points @ self.mount.T + self.mount_position
        world = body @ yaw.T + np.array([estimate.x, estimate.y, 0.0])
        self.map.add_scan(world[world[:, 2] > -1.5])  # nothing below the water line

    def commands(self, estimate, readings) -> dict[str, float] | None:
        """Thruster commands for one control period from the pose ``estimate`` and the latest ``readings``."""
        scan = readings.get(self.name)
        if scan is not None and scan.t != self._heard:
            self._heard = scan.t
            self._map_scan(scan, estimate)
        here = np.array([estimate.x, estimate.y])
        if self.gate is not None and self.beyond and (here - self.gate[1]) @ self.gate[2] > PAST:
            self.used.update(self.gate[0])
            self.passed += 1
            self.gate, self.beyond = None, False
        if self.gate is None:
            self.gate = find_gate(self.map.buoys(), self.used, estimate.x, estimate.y)
        if self.gate is None:  # nothing (more) in sight: hold the heading, slowly
            self.autopilot.set_speed(0.3)
            self.autopilot.set_heading(estimate.yaw)
        else:
            _, middle, normal = self.gate
            before = middle - LEAD * normal
            if not self.beyond and ((here - before) @ normal > -1.0 or np.hypot(*(here - before)) < 2.0):
                self.beyond = True
            target = middle + LEAD * normal if self.beyond else before
            self.autopilot.set_speed(self.speed)
            self.autopilot.set_heading(math.atan2(target[1] - estimate.y, target[0] - estimate.x))
        e = estimate
        return self.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)
