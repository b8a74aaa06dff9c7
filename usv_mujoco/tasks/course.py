"""A follow-the-path course as VRX's ``short_navigation_course_N`` models lay it out (VRX_TASKS_MORE.md §2).

A course has a world pose (x0, y0 [m], yaw [rad]) and, in its own frame, gates (a red marker and the other one:
white for gate 0, black for the last, green between; red at z = 0, the others at z = 0.2 m) and obstacles
(black round buoys). World position = (x0, y0) + R(yaw) (x, y). VRX's gate rule names the red marker "left"
(:mod:`usv_mujoco.tasks.kernels.path`); the courses are run so that it lies on the starboard side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.world.objects import WorldObject

__all__ = ["Course", "course_from_dict"]

#: marker heights [m] in the course frame: red, the others
RED_Z, OTHER_Z = 0.0, 0.2


@dataclass(frozen=True)
class Course:
    """A course (module docstring): ``pose`` (x0, y0 [m], yaw [rad]); ``gates`` ((red x, y), (other x, y)) in
    the course frame [m]; ``obstacles`` (x, y) in the course frame [m]."""

    pose: tuple[float, float, float]
    gates: tuple[tuple[tuple[float, float], tuple[float, float]], ...]
    obstacles: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        if not self.gates:
            raise UsvError("a course needs at least one gate")

    def world(self, x: float, y: float) -> tuple[float, float]:
        """A course-frame point in world ENU [m]."""
        x0, y0, yaw = self.pose
        c, s = math.cos(yaw), math.sin(yaw)
        return x0 + c * x - s * y, y0 + s * x + c * y

    def markers(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(left, right) marker positions of each gate, world ENU [m] (left: the red one)."""
        out = []
        for red, other in self.gates:
            out.append((np.array([*self.world(*red), RED_Z]), np.array([*self.world(*other), OTHER_Z])))
        return out

    def gate_rows(self) -> np.ndarray:
        """The (n, 6) gate rows :func:`usv_mujoco.tasks.kernels.path.path_step` takes: centre, crossing yaw's
        cos and sin, width (the 3-D distance of the markers), as VRX's ``Gate::Update`` computes them."""
        rows = []
        for left, right in self.markers():
            v1 = (left - right) / np.linalg.norm(left - right)
            yaw = math.atan2(v1[0], -v1[1])  # ẑ × v1 = (−v1_y, v1_x, 0)
            middle = (left + right) / 2
            rows.append([middle[0], middle[1], math.cos(yaw), math.sin(yaw), float(np.linalg.norm(left - right)),
                         0.0])  # fmt: skip
        return np.array(rows)

    def objects(self) -> tuple[WorldObject, ...]:
        """The course's buoys as objects in the water (names as VRX's: red_bound_k, green_bound_k, obstacle_k)."""
        out = []
        n = len(self.gates)
        for k, (left, right) in enumerate(self.markers()):
            colour = "white" if k == 0 else "black" if k == n - 1 else "green"
            out.append(WorldObject("mb_marker_buoy_red", f"red_bound_{k}", tuple(left)))  # type: ignore[arg-type]
            out.append(WorldObject(f"mb_marker_buoy_{colour}", f"green_bound_{k}", tuple(right)))  # type: ignore[arg-type]
        for k, (x, y) in enumerate(self.obstacles):
            out.append(WorldObject("mb_round_buoy_black", f"obstacle_{k}", (*self.world(x, y), 0.0)))
        return tuple(out)


#: the least distance between a gate's markers [m]
MIN_GATE = 1.0


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _pair(value: Any, where: str) -> tuple[float, float]:
    if not (isinstance(value, list) and len(value) == 2 and all(_finite(v) for v in value)):
        raise UsvError(f"{where} must be [x, y] (m, finite), got {value!r}")
    return float(value[0]), float(value[1])


def course_from_dict(value: Any) -> tuple[tuple[int, ...], Course]:
    """(runs, course) of a ``[[task.courses]]`` table: runs, pose = [x0, y0, yaw_rad], gates = [{ red = [x, y],
    other = [x, y] }, ...], obstacles = [[x, y], ...]."""
    if not isinstance(value, Mapping) or not {"runs", "pose", "gates"} <= set(value) or set(value) - {
            "runs", "pose", "gates", "obstacles"}:  # fmt: skip
        raise UsvError(f"each [[task.courses]] needs runs, pose = [x, y, yaw_rad], gates (and obstacles), got "
                       f"{value!r}")  # fmt: skip
    pose = value["pose"]
    if not (isinstance(pose, list) and len(pose) == 3 and all(_finite(v) for v in pose)):
        raise UsvError(f"task.courses pose must be [x, y, yaw_rad] (finite numbers), got {pose!r}")
    gates = []
    for g in value["gates"] if isinstance(value["gates"], list) else [None]:
        if not isinstance(g, Mapping) or set(g) != {"red", "other"}:
            raise UsvError(f"a course gate is {{ red = [x, y], other = [x, y] }} (course frame, m), got {g!r}")
        red, other = _pair(g["red"], "a gate's red"), _pair(g["other"], "a gate's other")
        if math.hypot(red[0] - other[0], red[1] - other[1]) < MIN_GATE:
            raise UsvError(f"a course gate's markers must be at least {MIN_GATE} m apart, got {g!r}")
        gates.append((red, other))
    obstacles = value.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise UsvError(f"task.courses obstacles must be a list of [x, y] (m), got {obstacles!r}")
    obstacles = tuple(_pair(o, "an obstacle") for o in obstacles)
    runs = value["runs"]
    if not isinstance(runs, list):
        raise UsvError(f"task.courses runs must be a list, got {runs!r}")
    return tuple(runs), Course((float(pose[0]), float(pose[1]), float(pose[2])), tuple(gates), obstacles)
