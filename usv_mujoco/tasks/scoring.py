"""VRX's scoring of station keeping and wayfinding, exactly (VRX_TASKS.md §1–2), and the task life cycle.

Per physics step while the task is running, with the vessel pose (x, y [m], heading ψ [rad], the ZYX
Euler z angle of base_link) and a goal (g_x, g_y, g_ψ)::

    d       = sqrt((g_x − x)² + (g_y − y)²)                 [m]
    e_ψ     = π − | |g_ψ − ψ| − π |                          [rad], in [0, π] (angles wrapped to (−π, π])
    poseErr = d + 0.75^d · e_ψ     (head error on, VRX's default)     or     poseErr = d   (off)

Station keeping scores the mean of poseErr over the running samples; wayfinding keeps, for every
waypoint, the running minimum of its poseErr and scores the mean of those minima (no order, no time
term). Lower is better. VRX 2019's older heading term, d + (1 − | |g_ψ − ψ| − π | / π), is
:func:`pose_error_2019`, for comparison with the published 2019 results.

The life cycle (:class:`TaskClock`): ``initial`` → ``ready`` → ``running`` → ``finished``, each
for its duration; the physics step ending at time t is scored when initial + ready < t ≤ initial +
ready + running (to within :data:`usv_mujoco.sim_time.TIME_SLACK`), so a 300 s run at 4 ms has exactly 75 000 samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import wrap_rows
from usv_mujoco.sim_time import TIME_SLACK  # a step ending at a state boundary belongs to that state
from usv_mujoco.tasks.kernels.score import (
    HEAD_ERROR_BASE,
    MAX_GOALS,
    monitor_step,
    pose_error_rows,
    score_of,
    task_state_of,
)

#: the task states, by their index in the log's ``task_state`` column
STATES = ("initial", "ready", "running", "finished")

__all__ = [
    "HEAD_ERROR_BASE",
    "STATES",
    "ScoreKeeper",
    "TaskClock",
    "competition_environment",
    "pose_error",
    "pose_error_2019",
    "score_from_log",
]


def _distance_and_heading(x, y, yaw, goal) -> tuple[np.ndarray, np.ndarray]:
    """Distance d [m] and heading error e_ψ = |wrap(g_ψ − ψ)| [rad] in [0, π] (VRX's π − | |g_ψ − ψ| − π |
    of headings in (−π, π], written without wrapping each heading)."""
    gx, gy, gyaw = goal
    d = np.hypot(gx - np.asarray(x, float), gy - np.asarray(y, float))
    return d, np.abs(_wrap(gyaw - np.asarray(yaw, float)))


def _wrap(angles) -> np.ndarray:
    """The one wrap (:func:`usv_mujoco.physics.frames.wrap_angle`) over an array of any shape, compiled."""
    a = np.asarray(angles, dtype=float)
    flat = np.ascontiguousarray(a).reshape(-1)
    out = np.empty_like(flat)
    wrap_rows(flat, out)
    return out.reshape(a.shape)


def pose_error(x, y, yaw, goal: tuple[float, float, float], head_error: bool = True):
    """VRX's poseErr of pose(s) (x, y [m], yaw [rad]) to ``goal`` = (g_x, g_y, g_ψ) (module docstring; computed
    by :func:`usv_mujoco.tasks.kernels.score.pose_error_of`): a float for a pose, an array for arrays."""
    xs, ys, yaws = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, yaw)))
    out = np.empty(xs.size)
    gx, gy, gyaw = (float(v) for v in goal)
    pose_error_rows(np.ascontiguousarray(xs).reshape(-1), np.ascontiguousarray(ys).reshape(-1),
                    np.ascontiguousarray(yaws).reshape(-1), gx, gy, gyaw, bool(head_error), out)  # fmt: skip
    return float(out[0]) if xs.ndim == 0 else out.reshape(xs.shape)


def pose_error_2019(x, y, yaw, goal: tuple[float, float, float]):
    """VRX 2019's pose error, d + (1 − | |g_ψ − ψ| − π | / π) = d + e_ψ / π (its published results use it)."""
    d, e = _distance_and_heading(x, y, yaw, goal)
    return d + e / np.pi


@dataclass(frozen=True)
class TaskClock:
    """Durations [s] of the states; defaults: VRX's competition task worlds (10 s, 10 s, 300 s)."""

    initial: float = 10.0
    ready: float = 10.0
    running: float = 300.0

    def __post_init__(self) -> None:
        for name in ("initial", "ready", "running"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise UsvError(f"task {name} duration must be a finite number of seconds >= 0, got {v!r}")
        if self.running <= 0:
            raise UsvError(f"task running duration must be > 0 s, got {self.running!r}")

    @property
    def start(self) -> float:
        """When running starts [s]."""
        return self.initial + self.ready

    @property
    def end(self) -> float:
        """When the task finishes [s]."""
        return self.initial + self.ready + self.running

    def state(self, t: float) -> str:
        """``"initial"``, ``"ready"``, ``"running"`` or ``"finished"`` for the step ending at time ``t`` [s]."""
        return STATES[task_state_of(float(t), float(self.initial), float(self.ready), float(self.running))]

    def as_array(self) -> np.ndarray:
        """(initial, ready, running) [s], as the compiled monitor takes them."""
        return np.array([self.initial, self.ready, self.running], dtype=float)

    def scored(self, t) -> np.ndarray:
        """Whether the steps ending at times ``t`` are scored (running)."""
        t = np.asarray(t, dtype=float)
        return (t > self.start + TIME_SLACK) & (t <= self.end + TIME_SLACK)


class ScoreKeeper:
    """VRX's score, updated once per physics step while running.

    Args:
        goals: (g_x, g_y, g_ψ) per goal: one for station keeping, one per waypoint for wayfinding.
        task: ``"station-keeping"`` or ``"wayfinding"``.
        head_error: include the heading term (VRX's default).

    Attributes:
        samples: running samples so far; minima: per-goal minima (wayfinding); total: Σ poseErr (station keeping).
    """

    def __init__(self, goals, task: str, head_error: bool = True) -> None:
        if task not in ("station-keeping", "wayfinding"):
            raise UsvError(f"task must be station-keeping or wayfinding, got {task!r}")
        goals = [tuple(float(v) for v in g) for g in goals]
        if not goals or any(len(g) != 3 or not all(math.isfinite(v) for v in g) for g in goals):
            raise UsvError(f"goals must be (x [m], y [m], heading [rad]) triples of finite numbers, got {goals!r}")
        if task == "station-keeping" and len(goals) != 1:
            raise UsvError(f"station keeping has one goal, got {len(goals)}")
        if len(goals) > MAX_GOALS:
            raise UsvError(f"a task scores at most {MAX_GOALS} goals, got {len(goals)}")
        self.goals, self.task, self.head_error = goals, task, head_error
        #: the score's state (usv_mujoco/tasks/kernels/score.py): samples, Σ poseErr of goal 0, minimum per goal
        self.keeper = np.array([0.0, 0.0, *([math.inf] * len(goals))])
        #: the goals as an (n, 3) array
        self.goal_array = np.array(goals, dtype=float).reshape(-1, 3)

    @property
    def samples(self) -> int:
        return int(self.keeper[0])

    @property
    def total(self) -> float:
        return float(self.keeper[1])

    @property
    def minima(self) -> list[float]:
        return [float(v) for v in self.keeper[2:]]

    def errors(self, x: float, y: float, yaw: float) -> list[float]:
        """poseErr to every goal."""
        return [float(pose_error(x, y, yaw, g, self.head_error)) for g in self.goals]

    def update(self, x: float, y: float, yaw: float) -> list[float]:
        """Score one running sample; returns its poseErr per goal."""
        probe = np.zeros(len(self.goals) + 2)
        always = np.array([0.0, 0.0, math.inf])  # a clock in which every time is running
        monitor_step(1.0, float(x), float(y), float(yaw), always, self.goal_array, bool(self.head_error),
                     self.task == "station-keeping", self.keeper, probe)  # fmt: skip
        return [float(v) for v in probe[1:-1]]

    @property
    def score(self) -> float:
        """The task score so far (NaN before the first running sample)."""
        return float(score_of(self.keeper, self.task == "station-keeping"))


def score_from_log(t, x, y, yaw, goals, task: str, clock: TaskClock | None = None, head_error: bool = True):
    """The task score recomputed from a logged trajectory (one row per physics step; times ``t`` [s] of the
    step ends, pose x, y [m], yaw [rad]); the same value :class:`ScoreKeeper` reaches step by step.

    Returns:
        (score, number of running samples).
    """
    clock = clock or TaskClock()
    keep = clock.scored(t)
    xs, ys, yaws = (np.asarray(v, float)[keep] for v in (x, y, yaw))
    if xs.size == 0:
        return math.nan, 0
    keeper = ScoreKeeper(goals, task, head_error)  # validates the goals and the task
    errors = np.array([pose_error(xs, ys, yaws, g, head_error) for g in keeper.goals])
    if task == "station-keeping":
        return float(np.sum(errors[0]) / xs.size), int(xs.size)
    return float(np.mean(errors.min(axis=1))), int(xs.size)


#: VRX 2023 phase-2 conditions (VRX_TASKS.md §3): run → (waves gain, period [s], direction [deg]), wind per
#: task (speed [m/s], towards [deg ENU], gust gain [m/s]); gust time constant 2 s; runs 3-5 repeat 0-2.
_WAVES = {0: None, 1: (0.6, 6.0, 45.0), 2: (0.8, 6.0, 0.0)}
_WIND = {
    "station-keeping": {0: None, 1: (5.0, 120.0, 2.0), 2: (7.0, 265.0, 1.5)},
    "wayfinding": {0: None, 1: (4.0, 315.0, 2.0), 2: (8.0, 244.0, 2.0)},
}
#: the worlds' seeds, by condition (runs 0/3, 1/4, 2/5)
_SEEDS = {0: 10, 1: 15, 2: 12}
#: the tasks whose worlds have their own waves and seeds: VRX 2023's acoustic perception worlds
#: (``practice_2023_acoustic_perception{0,1,2}_task.sdf``, phase 2's 3-5 repeat them; waves' direction there in
#: radians: 0.785, 1.571); a task → (waves, wind, seed) per condition
_OWN_WORLDS: dict[str, dict[int, tuple[Any, Any, int]]] = {
    "acoustic-perception": {0: (None, None, 10), 1: ((0.6, 6.0, 45.0), (3.0, 96.0, 2.0), 11),
                            2: ((2.0, 2.0, 90.0), (8.0, 17.0, 4.0), 19)},
    # practice_2023_follow_path{0,1,2}_task.sdf (phase 2's 3 is run 0's world with course 3)
    "follow-path": {0: (None, None, 10), 1: ((0.6, 6.0, 45.0), (5.0, 72.0, 4.0), 7),
                    2: ((2.0, 2.0, 0.0), (9.0, 355.0, 5.0), 19)},
    # practice_2023_wildlife{0,1,2}_task.sdf (phase 2's 3-5 repeat their conditions)
    "wildlife": {0: (None, None, 10), 1: ((0.6, 6.0, 45.0), (3.7, 37.0, 3.0), 12),
                 2: ((0.8, 6.0, 180.0), (6.35, 359.0, 4.1), 11)},
    # practice_2023_perception{0,1,2}_task.sdf (no wind; runs 3-5: their conditions)
    "perception": {0: (None, None, 10), 1: ((0.6, 6.0, 45.0), None, 10), 2: ((2.0, 2.0, 0.0), None, 10)},
    # practice_2023_scan_dock_deliver{0,1,2}_task.sdf (phase 2's 3-5 repeat their conditions; waves' direction
    # there in radians: 0.785)
    "scan-dock-deliver": {0: (None, None, 10), 1: ((0.6, 6.0, 45.0), (3.0, 96.0, 2.0), 11),
                          2: ((2.0, 2.0, 0.0), (8.0, 17.0, 4.0), 19)},
    # practice_2023_acoustic_tracking{0,1,2}_task.sdf, phase2_2023_acoustic_tracking{3,4,5}.sdf: run 4 has run 2's
    # wind with run 1's waves (a run's own entry, where it has one, before its condition's)
    "acoustic-tracking": {0: (None, None, 10), 1: ((0.6, 6.0, 45.0), (3.0, 96.0, 2.0), 11),
                          2: ((0.8, 6.0, 45.0), (8.0, 17.0, 4.0), 19), 4: ((0.6, 6.0, 45.0), (8.0, 17.0, 4.0), 19)},
}  # fmt: skip


def competition_environment(task: str, run: int):
    """The :class:`~usv_mujoco.physics.values.Environment` of VRX 2023 run ``run`` (0–5) of ``task`` (the tables
    above give directions in degrees, as VRX's worlds do)."""
    from usv_mujoco.physics.values import Environment, Waves, Wind

    if task not in _WIND and task not in _OWN_WORLDS:
        raise UsvError(f"task must be one of {', '.join((*_WIND, *_OWN_WORLDS))}, got {task!r}")
    if isinstance(run, bool) or not isinstance(run, int) or not 0 <= run <= 5:
        raise UsvError(f"run must be an integer in [0, 5], got {run!r}")
    condition = run % 3
    if task in _OWN_WORLDS:
        worlds = _OWN_WORLDS[task]
        waves, wind, seed = worlds.get(run, worlds[condition])
    else:
        waves, wind, seed = _WAVES[condition], _WIND[task][condition], _SEEDS[condition]
    return Environment(
        wind=None
        if wind is None
        else Wind(speed=wind[0], direction=math.radians(wind[1]), gust_gain=wind[2], gust_tau=2.0),
        waves=None if waves is None else Waves(gain=waves[0], period=waves[1], direction=math.radians(waves[2])),
        seed=seed,
    )
