"""Read the light buoy, find the dock, dock in the bay of the first colour and shoot: the built-in solution of
VRX's scan-dock-deliver.

1. **Scan** (while the vessel waits, before running): the lidar's points above :data:`TALL` within
   :data:`LIGHT_REACH` are the light buoy; every second, half-way through the light's 1 s step, the camera that
   sees its panels (the pinhole projection of the tower at the panels' height) takes an image; the pure colour
   most pixels of a window around that point have (:func:`pure_colour`; none: dark) is the step's. The three
   colours after two dark steps are the sequence, reported when running starts.
2. **Find the dock**: every scan's points higher than :data:`TALL` above the water (the placards' boards; not
   the light buoy) gather into a map; three clusters in a line :data:`PLACARD_SPACING` apart are the placards,
   their line the dock's y axis; the low points (the piers) lie on the open side, which sets its x axis (into
   the bays) and so which end is bay 1. Until then the vessel heads for the tall points slowly.
3. **Choose a bay**: on the way to :data:`VIEW` m in front of the middle bay, once the three symbols are in the
   cameras' view (between :data:`VIEW_FAR` and :data:`VIEW_NEAR` in front), the cameras' images at the
   symbols' projections give each placard's colour; the bay whose colour is the light's first is taken
   (VRX's worlds put the correct bay there; the middle one if none matches).
4. **Dock and shoot**: along the bay's centre line (shifted so the launcher lines up with the big hole) to the
   point from which the ball, 6.5 m/s at the launcher's 59.6°, comes down through the hole; there it holds,
   fires its four shots once steady, and after :data:`STAY` s backs out to the bay's entrance, where VRX's
   rule scores the dock and ends the task.

The heading loop aims along the line with a look-ahead (line of sight, forwards and backwards). Plain math on
the readings: no MuJoCo, no true state. Units SI; world ENU z-up; angles [rad].
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.controllers.solutions.gate_runner import cluster_labels

__all__ = ["DockDeliverer", "pure_colour"]

#: points higher than this above the water are the tall objects (placards, the light's tower) [m]; the light is
#: the tall object within this of the start [m]
TALL, LIGHT_REACH = 1.0, 25.0
#: the placards' spacing [m] and its tolerance; the dock frame's features: the placards' x, the bays' y [m]
PLACARD_SPACING, SPACING_TOLERANCE = 6.0, 1.2
PLACARD_FACE, BAYS = 5.8, (3.0, 9.0, 15.0)
#: the map's cell [m]; the low cells near the placards that tell the piers' side
CELL, PIER_POINTS = 0.25, 40
#: where the bays are looked at from (dock frame x, in front of the middle bay) [m], and the span of dock x [m] in
#: which the placards are imaged once all three are in view; the big hole's offset from a
#: bay's centre line and its height [m]; the hole's x (dock frame) [m]
VIEW, BIG_HOLE, HOLE_Z, HOLE_X = -16.0, 0.59, 2.83, 5.95
VIEW_FAR, VIEW_NEAR = -30.0, -8.0
#: the time in the bay before backing out [s]; where it backs out to (the external zone's centre, dock x) [m];
#: the bay's mouth, where it lines up before going in (dock x) [m]; how long without getting further in is
#: stuck [s]
STAY, ENTRANCE, MOUTH, STUCK = 13.0, -3.5, -9.0, 10.0
#: line-of-sight look-ahead [m], approach and docking speeds [m/s]; where the piers begin (dock x) [m] and the
#: most the line's heading turns from the bay's axis between them [rad]
LOOK_AHEAD, CRUISE, SLOW = 4.0, 1.5, 0.6
PIERS, INSIDE_TURN = -3.0, math.radians(12.0)
#: the time between shots [s]: one projectile, brought back to the muzzle by each shot (VRX's)
SHOT_GAP = 2.5
#: a heading error [rad] beyond which the vessel turns (slowly, [m/s]) before it moves on
TURN_FIRST, TURN_SPEED = math.radians(20.0), 0.8
#: how near a point is reached [m] (the vessel turns there, under way)
ARRIVED = 4.0
#: the dock's footprint kept clear of (dock frame x0, x1, y0, y1) [m]: its blocks and half the vessel's length;
#: the corners a route goes round it by
FOOTPRINT = (-4.0, 10.0, -4.0, 22.0)
CORNERS = ((-5.5, -5.5), (-5.5, 23.5), (11.5, -5.5), (11.5, 23.5))
#: a pure colour's channels: those above this share of the brightest are lit, the others below LOW of it
HIGH, LOW, DARK = 0.5, 0.2, 40.0
COLOUR_NAMES = {(True, False, False): "red", (False, True, False): "green", (False, False, True): "blue",
                (True, True, False): "yellow"}  # fmt: skip


def pure_colour(pixels: np.ndarray, least: int = 4) -> str | None:
    """The pure colour (red, green, blue, yellow) most of the ``pixels`` (k, 3, 0-255) show, at least ``least``
    of them; None when fewer (dark, grey or the sky's and the water's mixed colours)."""
    p = np.asarray(pixels, float).reshape(-1, 3)
    top = p.max(axis=1)
    lit = p >= HIGH * top[:, None]
    pure = (top > DARK) & np.all(lit | (p < LOW * top[:, None]), axis=1)
    counts = {name: int(np.count_nonzero(pure & np.all(lit == key, axis=1))) for key, name in COLOUR_NAMES.items()}
    name, count = max(counts.items(), key=lambda kv: kv[1])
    return name if count >= least else None


class DockDeliverer:
    """Scan-dock-deliver's steps (module docstring) with ``autopilot`` (its speed and heading loops), the
    ``lidar`` and the ``cameras`` (their specs); ``launcher``: (muzzle [m] base_link frame, unit axis) and the
    ball's muzzle speed [m/s]."""

    def __init__(self, autopilot, lidar, cameras, launcher, speed: float, gps, imu) -> None:
        from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat

        self.autopilot, self.cameras, self.gps, self.imu = autopilot, tuple(cameras), gps, imu
        self.imu_mount = quat_to_mat(euler_zyx_to_quat(*imu.rpy))
        self.attitude = np.eye(3)  # base_link -> world, from the IMU
        self.lidar = lidar.name
        self.mount_position = np.asarray(lidar.position, float)
        self.mount = quat_to_mat(euler_zyx_to_quat(*lidar.rpy))
        self.muzzle, axis = (np.asarray(a, float) for a in launcher)
        self.range = _ball_range(self.muzzle, axis, speed)
        self.heave = 0.0  # base_link's height [m]: the GPS's altitude is too noisy for it; the waves' is small
        self.tall: set[tuple[int, int]] = set()  # the cells (CELL) of the tall points, world
        self.low: set[tuple[int, int]] = set()  # the cells of the low points (the piers), world
        self.light: np.ndarray = np.zeros(2)  # the light buoy's (x, y) [m] world (found: light_found)
        self.light_found = False
        self.steps: dict[int, str | None] = {}  # the light's colour at each 1 s step
        self.asked: tuple[str, float, int] | None = None  # (camera, time, what) of an image asked for
        self.colours: list[str] | None = None
        self.reported = False
        self.dock: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y [m], yaw [rad] (found: dock_found)
        self.dock_found = False
        self.bay: int | None = None
        self.symbols: list[str | None] = []
        self.phase = "scan"
        self.since: float | None = None
        self.keeper = None  # the approach to the viewpoint and to the bay's mouth (an ApproachAndHold)
        self.at_mouth = False  # turning at the bay's mouth
        self.progress = (0.0, 0.0)  # when the vessel last got 0.5 m further into the bay [s], and where [m]
        self.shots, self.last_shot = 0, -math.inf
        self._scan_t: float | None = None
        self._fit_t = -math.inf

    # -- what the sensors say
    def _world_points(self, scan, estimate) -> np.ndarray:
        body = scan.points @ self.mount.T + self.mount_position
        world = body @ self.attitude.T + np.array([estimate.x, estimate.y, self.heave])
        return world[world[:, 2] > 0.05]  # not the water

    def _map(self, estimate, readings) -> None:
        from usv_mujoco.physics.frames import rotation_from_quat

        imu = readings.get(self.imu.name)
        if imu is not None:
            q = imu.values
            sensor = np.array(rotation_from_quat(q["qw"], q["qx"], q["qy"], q["qz"])).reshape(3, 3)
            self.attitude = sensor @ self.imu_mount.T
        scan = readings.get(self.lidar)
        if scan is None or scan.t == self._scan_t or not len(scan.points):
            return
        self._scan_t = scan.t
        world = self._world_points(scan, estimate)
        tall = world[world[:, 2] > TALL][:, :2]
        if not self.light_found and len(tall):
            near = tall[np.hypot(*(tall - (estimate.x, estimate.y)).T) < LIGHT_REACH]
            if len(near):
                count, labels = cluster_labels(near, 1.5)
                sizes = np.bincount(labels, minlength=count)
                self.light = near[labels == int(np.argmax(sizes))].mean(axis=0)
                self.light_found = True
        if self.light_found:
            self.tall.update(_cells(tall[np.hypot(*(tall - self.light).T) > 3.0]))
            low = world[(world[:, 2] < 0.6) & (np.hypot(*(world[:, :2] - self.light).T) > 3.0)][:, :2]
            self.low.update(_cells(low))

    def _fit_dock(self) -> None:
        """The dock's pose from the placards (three tall clusters in a line) and the piers' side."""
        if len(self.tall) < 6:
            return
        tall = _centres(self.tall)
        count, labels = cluster_labels(tall, 1.5)
        centres = [tall[labels == k].mean(axis=0) for k in range(count) if np.count_nonzero(labels == k) >= 2]
        best = None
        for i, a in enumerate(centres):
            for j, b in enumerate(centres):
                if i == j:
                    continue
                d = b - a
                span = float(np.hypot(*d))
                if abs(span - 2.0 * PLACARD_SPACING) > 2.0 * SPACING_TOLERANCE:
                    continue
                mid = [m for k, m in enumerate(centres) if k not in (i, j) and
                       np.hypot(*(m - (a + b) / 2.0)) < SPACING_TOLERANCE]  # fmt: skip
                if mid and (best is None or span > best[0]):
                    best = (span, a, mid[0], b)
        if best is None:
            return
        _, a, m, b = best
        along = (b - a) / np.hypot(*(b - a))
        normal = np.array([along[1], -along[0]])  # x into the bays: away from the piers' side
        low = _centres(self.low)
        near = low[np.hypot(*(low - m).T) < 12.0]
        if len(near) < PIER_POINTS:  # the piers' side not seen yet
            return
        if float(np.mean((near - m) @ normal)) > 0.0:
            normal = -normal
        y_axis = np.array([-normal[1], normal[0]])  # z x x
        centre = (a + m + b) / 3.0
        origin = centre - PLACARD_FACE * normal - BAYS[1] * y_axis
        self.dock = (float(origin[0]), float(origin[1]), math.atan2(normal[1], normal[0]))
        self.dock_found = True

    def to_dock(self, x: float, y: float) -> tuple[float, float]:
        """A world point in the dock frame."""
        dx, dy = x - self.dock[0], y - self.dock[1]
        c, s = math.cos(self.dock[2]), math.sin(self.dock[2])
        return c * dx + s * dy, -s * dx + c * dy

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.dock[2]), math.sin(self.dock[2])
        return self.dock[0] + c * x - s * y, self.dock[1] + s * x + c * y

    def _look(self, estimate, point, camera) -> tuple[int, int, float] | None:
        """The pixel of a world ``point`` (x, y, z) in ``camera`` and its distance [m] (None: not in view)."""
        dx, dy = point[0] - estimate.x, point[1] - estimate.y
        body = self.attitude.T @ np.array([dx, dy, point[2] - self.heave])
        pixel = camera.project(body)
        if pixel is None:
            return None
        u, v = int(round(pixel[0])), int(round(pixel[1]))
        if not (0 <= u < camera.width and 0 <= v < camera.height):
            return None
        return u, v, math.hypot(dx, dy)

    @staticmethod
    def _window(frame, u: int, v: int, half_u: int, half_v: int) -> np.ndarray:
        h, w = frame.image.shape[:2]
        return frame.image[max(0, v - half_v) : min(h, v + half_v + 1), max(0, u - half_u) : min(w, u + half_u + 1)]

    # -- scanning the light
    def _scan_light(self, estimate, readings, capture) -> None:
        """Ask for an image half-way through each of the light's 1 s steps; read the colour of the image asked
        for (its step: the image's time's)."""
        t = estimate.t
        if self.asked is not None:
            name, when, _ = self.asked
            frame = readings.get(name)
            if frame is not None and frame.t > when:
                camera = next(c for c in self.cameras if c.name == name)
                seen = self._look(estimate, (*self.light, 1.62), camera)
                if seen is not None:
                    u, v, d = seen
                    half = max(3, int(0.5 * camera.focal / d))
                    self.steps[int(math.floor(frame.t))] = pure_colour(self._window(frame, u, v, half, half))
                self.asked = None
                self._decode()
            return
        k = int(math.floor(t))
        if not self.light_found or k in self.steps or t - k < 0.45:
            return
        for camera in self.cameras:
            if self._look(estimate, (*self.light, 1.62), camera) is not None:
                capture(camera.name)
                self.asked = (camera.name, t, k)
                return

    def _decode(self) -> None:
        """The three colours after two dark steps, once seen."""
        for k in sorted(self.steps):
            row = [self.steps.get(k + i, "?") for i in range(5)]
            if row[0] is None and row[1] is None and all(isinstance(c, str) and c != "?" for c in row[2:]):
                self.colours = [str(c) for c in row[2:]]
                return

    # -- driving
    def _along(self, estimate, line_y: float, target_x: float, speed: float) -> dict[str, float]:
        """Follow the dock-frame line y = ``line_y`` toward x = ``target_x``, at most ``speed`` [m/s] (backwards
        when the target is behind), facing into the bays."""
        x, y = self.to_dock(estimate.x, estimate.y)
        ahead = target_x - x
        v = max(-speed, min(speed, 0.5 * ahead))
        cross = line_y - y
        turn = max(-INSIDE_TURN, min(INSIDE_TURN, math.atan2(cross, LOOK_AHEAD))) if x > PIERS else math.atan2(
            cross, LOOK_AHEAD)  # fmt: skip
        heading = self.dock[2] + (turn if v >= 0 else -turn)
        error = abs(math.remainder(heading - estimate.yaw, 2.0 * math.pi))
        self.autopilot.set_speed(v * math.cos(min(error, math.pi / 2.0)) ** 4)
        self.autopilot.set_heading(heading)
        e = estimate
        return self.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)

    def _towards(self, estimate, x: float, y: float, speed: float) -> dict[str, float]:
        """Head for the world point (x, y), at most ``speed`` [m/s]: slower the more the heading is off (beyond
        :data:`TURN_FIRST` at :data:`TURN_SPEED`: the heading loop turns the hull only under way), so that it does
        not circle the point."""
        heading = math.atan2(y - estimate.y, x - estimate.x)
        error = abs(math.remainder(heading - estimate.yaw, 2.0 * math.pi))
        self.autopilot.set_speed(TURN_SPEED if error > TURN_FIRST else speed * math.cos(error) ** 4)
        self.autopilot.set_heading(heading)
        e = estimate
        return self.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)

    def commands(self, estimate, readings, task) -> dict[str, float] | None:
        """Thruster commands for one control period (None: hold still, before the vessel is released)."""
        self._map(estimate, readings)
        t, state = estimate.t, task.state(estimate.t)
        if self.colours is None:
            self._scan_light(estimate, readings, task.capture)
        if state == "running" and not self.reported:
            task.report_colours(self.colours or ["red", "green", "blue"])
            self.reported = True
        if state == "initial" or (state == "ready" and self.colours is None):
            return {name: 0.0 for name in task.thrusters}
        if t - self._fit_t > 1.0 and self.phase in ("scan", "find", "view"):
            self._fit_t = t
            self._fit_dock()
        if self.phase == "scan":
            self.phase = "find"
        if self.phase == "find":
            if not self.dock_found:
                return self._find(estimate)
            self.phase = "view"
        if self.phase == "view":
            return self._view(estimate, readings, task)
        return self._dock(estimate, task)

    def _find(self, estimate) -> dict[str, float]:
        """Towards the tall things seen (the placards), slowly ahead before any."""
        tall = _centres(self.tall)
        if not len(tall):  # nothing tall seen yet: ahead, slowly
            return self._towards(estimate, estimate.x + math.cos(estimate.yaw), estimate.y + math.sin(estimate.yaw),
                                 0.5)  # fmt: skip
        far = tall.mean(axis=0)
        return self._towards(estimate, float(far[0]), float(far[1]), 1.0)

    def _view(self, estimate, readings, task) -> dict[str, float]:
        """Towards the viewpoint (round the dock where it is in the way); the placards imaged as soon as the three
        symbols are in the cameras' view from in front of the dock, the bay chosen from them."""
        x, y = self.to_dock(estimate.x, estimate.y)
        via = _route((x, y), (VIEW, BAYS[1]))
        if via != (VIEW, BAYS[1]):  # round the dock first
            return self._towards(estimate, *self.to_world(*via), CRUISE)
        if self.asked is None and VIEW_FAR < x < VIEW_NEAR and self._symbols_seen(estimate):
            for camera in self.cameras:
                task.capture(camera.name)
            self.asked = ("placards", estimate.t, -1)
        elif self.asked is not None and self.asked[0] == "placards":
            self._read_placards(estimate, readings)
        d = math.hypot(x - VIEW, y - BAYS[1])
        if d > ARRIVED:
            return self._towards(estimate, *self.to_world(VIEW, BAYS[1]), max(0.3, min(CRUISE, 0.3 * d)))
        return self._face(estimate)

    def _symbols_seen(self, estimate) -> bool:
        """Whether each placard's symbol is in some camera's view."""
        return all(any(self._look(estimate, (*self.to_world(PLACARD_FACE - 0.12, yc), 1.5), c) is not None
                       for c in self.cameras) for yc in BAYS)  # fmt: skip

    def _dock(self, estimate, task) -> dict[str, float]:
        """The bay: to its mouth, in along its line (backing out to try again when caught), held there while the
        shots go, then out to its entrance."""
        t = estimate.t
        line = BAYS[self._bay()] + BIG_HOLE - self.muzzle[1]
        stop = HOLE_X - self.muzzle[0] - self.range
        x, y = self.to_dock(estimate.x, estimate.y)
        heading_error = abs(math.remainder(estimate.yaw - self.dock[2], 2.0 * math.pi))
        if self.phase == "approach":  # to the bay's mouth, then turn to face into it
            mx, my = self.to_world(MOUTH, line)
            d = math.hypot(mx - estimate.x, my - estimate.y)
            if d > ARRIVED and not self.at_mouth:
                return self._towards(estimate, mx, my, max(0.3, min(CRUISE, 0.3 * d)))
            self.at_mouth = d < 2.0 * ARRIVED
            if heading_error < math.radians(10.0):  # facing in: the line does the rest
                self.phase, self.progress, self.at_mouth = "enter", (t, x), False
            return self._face(estimate)
        if self.phase == "enter":
            if abs(x - stop) < 0.3:
                self.phase, self.since = "hold", t
            elif x > self.progress[1] + 0.5:
                self.progress = (t, x)
            elif t - self.progress[0] > STUCK:  # caught on a pier: back out, and again
                self.phase, self.progress = "back", (t, x)
            return self._along(estimate, line, stop, SLOW)
        if self.phase == "back":
            if x < MOUTH + 2.0 or t - self.progress[0] > 2.0 * STUCK:
                self.phase, self.progress = "approach", (t, x)
            return self._along(estimate, line, MOUTH, SLOW)
        if self.phase == "hold":
            steady = abs(x - stop) < 0.4 and abs(y - line) < 0.3 and heading_error < math.radians(4.0)
            assert self.since is not None
            if steady and t - self.since > 3.0 and t - self.last_shot > SHOT_GAP and self.shots < 4:
                task.fire()
                self.shots, self.last_shot = self.shots + 1, t
            if t - self.since > STAY and self.shots >= 4 or t - self.since > STAY + 15.0:
                self.phase = "exit"
            return self._along(estimate, line, stop, SLOW)
        return self._along(estimate, BAYS[self._bay()], ENTRANCE - 1.0, SLOW)

    def _bay(self) -> int:
        """The bay (0-2) docked in: the one chosen, the middle one until then."""
        return 1 if self.bay is None else self.bay

    def _read_placards(self, estimate, readings) -> None:
        """Once the images asked for have come: each placard's colour at its symbol's projection, the bay of the
        light's first colour taken (the middle one if none shows it), on to its mouth."""
        frames = {c.name: readings.get(c.name) for c in self.cameras}
        assert self.asked is not None
        if not any(f is not None and f.t > self.asked[1] for f in frames.values()):
            return
        self.symbols = []
        for bay in range(3):
            sx, sy = self.to_world(PLACARD_FACE - 0.12, BAYS[bay])
            colour = None
            for camera in self.cameras:
                frame = frames[camera.name]
                seen = self._look(estimate, (sx, sy, 1.5), camera) if frame is not None else None
                if seen is not None and colour is None:
                    u, v, d = seen
                    half = max(2, int(0.3 * camera.focal / d))
                    colour = pure_colour(self._window(frame, u, v, half, half))
            self.symbols.append(colour)
        first = (self.colours or ["red"])[0]
        self.bay = self.symbols.index(first) if first in self.symbols else 1
        self.asked = None
        self.phase, self.progress = "approach", (estimate.t, 0.0)

    def _face(self, estimate) -> dict[str, float]:
        """Turn to face into the bays, creeping ahead (:data:`TURN_SPEED`)."""
        x, y = self.to_dock(estimate.x, estimate.y)
        return self._towards(estimate, *self.to_world(x + 30.0, y), 0.2)


def _crosses(a, b, box=FOOTPRINT) -> bool:
    """Whether the segment from ``a`` to ``b`` (dock frame) passes through the rectangle ``box`` (x0, x1, y0, y1)
    (Liang-Barsky clipping)."""
    t0, t1 = 0.0, 1.0
    d = (b[0] - a[0], b[1] - a[1])
    for p, q in ((-d[0], a[0] - box[0]), (d[0], box[1] - a[0]), (-d[1], a[1] - box[2]), (d[1], box[3] - a[1])):
        if p == 0.0:
            if q < 0.0:
                return False
        elif p < 0.0:
            t0 = max(t0, q / p)
        else:
            t1 = min(t1, q / p)
        if t0 > t1:
            return False
    return True


def _route(start, goal) -> tuple[float, float]:
    """The next point (dock frame) of the shortest way from ``start`` to ``goal`` round the dock's footprint: the
    goal itself when in sight, else one of its :data:`CORNERS` (a shortest path over the corners in sight of one
    another)."""
    nodes = [tuple(start), *CORNERS, tuple(goal)]
    n = len(nodes)
    far = [math.inf] * n
    far[n - 1] = 0.0
    for _ in range(n):  # Bellman-Ford from the goal over the visibility graph
        for i in range(n):
            for j in range(n):
                if i != j and not _crosses(nodes[i], nodes[j]):
                    far[i] = min(far[i], math.hypot(nodes[i][0] - nodes[j][0], nodes[i][1] - nodes[j][1]) + far[j])
    best = min((j for j in range(1, n) if not _crosses(nodes[0], nodes[j])), default=n - 1,
               key=lambda j: math.hypot(nodes[0][0] - nodes[j][0], nodes[0][1] - nodes[j][1]) + far[j])  # fmt: skip
    return (float(nodes[best][0]), float(nodes[best][1]))


def _cells(points: np.ndarray) -> set[tuple[int, int]]:
    """The map cells (:data:`CELL` squares) of 2-D world ``points``."""
    return {(int(i), int(j)) for i, j in np.floor(points / CELL).astype(np.int64)}


def _centres(cells: set[tuple[int, int]]) -> np.ndarray:
    """(k, 2) the centres [m] of map ``cells``."""
    return (np.array(sorted(cells), dtype=float).reshape(-1, 2) + 0.5) * CELL


def _ball_range(muzzle: np.ndarray, axis: np.ndarray, speed: float) -> float:
    """The horizontal distance [m] from the muzzle at which the ball, shot at ``speed`` [m/s] along ``axis``, comes
    down to the hole's height (the vessel level, at rest)."""
    g = 9.81
    vx, vz = speed * math.hypot(axis[0], axis[1]), speed * axis[2]
    rise = HOLE_Z - muzzle[2]
    t = (vz + math.sqrt(max(0.0, vz * vz - 2.0 * g * rise))) / g
    return vx * t
