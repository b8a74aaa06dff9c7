"""Find the objects shown to the vessel, tell their type and place, report them: the built-in solution of VRX's
perception task.

Each new lidar scan (its points, placed in world ENU with the GPS/IMU pose estimate; the lidar's mount is level) is
clustered (:func:`usv_mujoco.controllers.solutions.gate_runner.cluster_labels`); a cluster within :data:`REACH` not
near a landmark reported in the last :data:`MEMORY` s is a new object. Its shape says its family: a marker buoy
(1.15 m tall, its top 0.575 m above the water) shows points higher than :data:`MARKER_TOP` or over more than
:data:`MARKER_EXTENT` of height, a round buoy (a 0.5 m sphere) neither; the heights above the water are the GPS's
(its altitude less its mount's height: the vessel's heave); beyond :data:`FAR` the beams are too far apart to tell
and it is taken for a marker. Its colour comes from the cameras: the
vessel asks each camera that sees the object's centre (the pinhole projection of its mount,
:meth:`usv_mujoco.sensors.camera.CameraSpec.project`) for an image, and at the next period takes the mean
colour of a small patch there; the family's colour nearest it (each catalogue colour scaled by the
brightness that fits it best: shading darkens) names the type, e.g. ``mb_marker_buoy_red``. The report is the
cluster's centre in WGS-84. Plain math on the readings: no MuJoCo, no true state.

Units SI; world ENU z-up; angles [rad].
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.controllers.solutions.gate_runner import cluster_labels

__all__ = ["LandmarkReporter", "colour_of"]

#: how far an object is looked for [m], how long a reported place is remembered [s], how near to it a cluster
#: is the same object [m]
REACH, MEMORY, SAME = 40.0, 6.0, 1.5
#: the height above the water [m] a marker buoy's points reach above (a round buoy's top: 0.25 m), the height
#: [m] its points span more than (a round buoy's: at most 0.5 m), the distance [m] beyond which the beams, 2°
#: apart, are too sparse to tell
MARKER_TOP, MARKER_EXTENT, FAR = 0.33, 0.55, 12.0
#: the families' colours (the catalogue's, 0-1) and the patch's half size [px]
COLOURS = {
    "mb_marker_buoy": {"red": (0.8, 0.05, 0.05), "green": (0.05, 0.6, 0.1), "white": (0.92, 0.92, 0.92),
                       "black": (0.06, 0.06, 0.06)},
    "mb_round_buoy": {"orange": (1.0, 0.45, 0.0), "black": (0.06, 0.06, 0.06)},
}  # fmt: skip
PATCH = 2


def colour_of(mean_rgb, family: str) -> str:
    """The colour of ``family`` nearest the patch's mean (0-1), each colour scaled by its best-fitting brightness
    in [0.5, 1.3]."""
    c = np.asarray(mean_rgb, float)
    best, name = math.inf, ""
    for colour, rgb in COLOURS[family].items():
        p = np.asarray(rgb)
        k = min(1.3, max(0.5, float(c @ p / (p @ p))))
        d = float(np.linalg.norm(c - k * p))
        if d < best:
            best, name = d, colour
    return name


class LandmarkReporter:
    """Perception's reports (module docstring) from the ``lidar`` and the ``cameras`` (their specs), positions in
    WGS-84 around ``origin``."""

    def __init__(self, lidar, cameras, origin, gps=None) -> None:
        self.lidar, self.cameras, self.origin = lidar, tuple(cameras), origin
        self.gps = gps  # the GPS's spec: its altitude gives the vessel's heave (None: heights from base_link's 0)
        self.heave = 0.0
        self.mount = np.asarray(lidar.position, float)
        self.reported: list[tuple[float, float, float]] = []  # (x, y, t) of each report
        self.pending: list[tuple[float, float, float, str]] = []  # (x, y, z of its centre, family) awaiting images
        self.asked_at: float | None = None
        self._scan_t: float | None = None

    def _objects(self, scan, estimate) -> list[tuple[float, float, float, float]]:
        """(x, y, top above the water, the height its points span) [m] world of each cluster of a scan."""
        c, s = math.cos(estimate.yaw), math.sin(estimate.yaw)
        body = scan.points + self.mount
        world = np.column_stack([estimate.x + c * body[:, 0] - s * body[:, 1],
                                 estimate.y + s * body[:, 0] + c * body[:, 1], body[:, 2] + self.heave])  # fmt: skip
        count, labels = cluster_labels(world[:, :2])
        groups = [world[labels == k] for k in range(count)]
        return [(float(g[:, 0].mean()), float(g[:, 1].mean()), float(g[:, 2].max()), float(np.ptp(g[:, 2])))
                for g in groups]  # fmt: skip

    def _known(self, x: float, y: float, t: float) -> bool:
        near = [(px, py) for px, py, _, _ in self.pending] + [(px, py) for px, py, pt in self.reported
                                                             if t - pt < MEMORY]  # fmt: skip
        return any(math.hypot(x - px, y - py) < SAME for px, py in near)

    def look(self, estimate, readings, report, capture) -> None:
        """One control period: new objects in the latest scan, their images asked for; objects whose images came
        typed and reported through ``report(type, latitude, longitude)``; ``capture(name)`` asks a camera."""
        t = estimate.t
        if self.pending and self.asked_at is not None:
            frames = {c.name: readings.get(c.name) for c in self.cameras}
            if all(f is None or f.t > self.asked_at for f in frames.values() if f is not None) and any(
                    f is not None and f.t > self.asked_at for f in frames.values()):  # fmt: skip
                self._report(estimate, frames, report, t)
        fix = readings.get(self.gps.name) if self.gps is not None else None
        if fix is not None:
            self.heave = fix.values["altitude"] - self.gps.position[2]
        scan = readings.get(self.lidar.name)
        if scan is None or scan.t == self._scan_t or not len(scan.points):
            return
        self._scan_t = scan.t
        for x, y, top, extent in self._objects(scan, estimate):
            distance = math.hypot(x - estimate.x, y - estimate.y)
            if distance > REACH or self._known(x, y, t):
                continue
            tall = top > MARKER_TOP or extent > MARKER_EXTENT or distance > FAR
            family = "mb_marker_buoy" if tall else "mb_round_buoy"
            self.pending.append((x, y, 0.3 if family == "mb_marker_buoy" else 0.1, family))
        if self.pending and self.asked_at is None:
            for camera in self.cameras:
                capture(camera.name)
            self.asked_at = t

    def _report(self, estimate, frames, report, t: float) -> None:
        from usv_mujoco.sensors.geodesy import to_geodetic

        c, s = math.cos(estimate.yaw), math.sin(estimate.yaw)
        for x, y, z, family in self.pending:
            dx, dy = x - estimate.x, y - estimate.y
            body = (c * dx + s * dy, -s * dx + c * dy, z)
            patches = []
            for camera in self.cameras:
                frame = frames.get(camera.name)
                pixel = camera.project(body) if frame is not None else None
                if pixel is None:
                    continue
                u, v = int(round(pixel[0])), int(round(pixel[1]))
                if PATCH <= u < camera.width - PATCH and PATCH <= v < camera.height - PATCH:
                    patches.append(frame.image[v - PATCH : v + PATCH + 1, u - PATCH : u + PATCH + 1].reshape(-1, 3))
            colour = colour_of(np.concatenate(patches).mean(axis=0) / 255.0, family) if patches else (
                "black")  # fmt: skip
            lat, lon, _ = to_geodetic(x, y, 0.0, self.origin)
            report(f"{family}_{colour}", float(lat), float(lon))
            self.reported.append((x, y, t))
        self.pending.clear()
        self.asked_at = None
