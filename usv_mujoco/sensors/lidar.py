"""A 3D lidar: ranges to the objects in the water along a fan of rays, through MuJoCo's ``mj_multiRay``.

VRX's WAM-V carries a 16-beam lidar (``lidar.xacro``, ``wamv_3d_lidar.xacro``, VRX_TASKS_MORE.md §7): at
(0.7, 0, 1.8) m on base_link, 10 Hz, 16 beams over −15°…+15° of elevation (2° apart), 1875 samples over
[−π, π] of azimuth, ranges 0.1–130 m, Gaussian noise σ 0.01 m, water not hit; a 32-beam option has 2187
samples over −0.186…0.54 rad. A scan casts one ray per (beam, sample) from the sensor's origin, in the
sensor frame along (cos ε cos α, cos ε sin α, sin ε) for elevation ε and azimuth α (both ends included, as
gz-sensors spaces them: step (max − min)/(n − 1)), turned into world axes by the mount and the hull's pose.
Only the objects' geoms are seen (:data:`usv_mujoco.world.scene.OBJECT_GROUP`): not the water, not the hull.
A ray that hits nothing within the range limits reads +inf; a hit reads its distance plus the noise.

Only the rays that can reach a seen geom are cast (:func:`fan_candidates`: those within the cone of a geom's
bounding sphere, MuJoCo's ``geom_rbound``, plus a sample and a beam of slack): every other ray misses, and the
rays cast are those of the whole fan, so a scan is the whole fan's, bit for bit (most rays of a course's
scan meet nothing: the 30,000 rays of a scan become a few hundred).

Units SI; world ENU z-up; body FLU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import mujoco
import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat
from usv_mujoco.physics.jit import compiled

__all__ = ["VRX2_LIDAR", "VRX2_LIDARS", "VRX2_LIDAR_32", "Lidar", "LidarRecorder", "LidarScan", "LidarSpec", "fan",
           "hits_to_ranges", "lidar_spec", "load_scan"]  # fmt: skip


@dataclass(frozen=True)
class LidarSpec:
    """A lidar: ``rate`` [Hz], mount ``position`` [m] / ``rpy`` [rad] on base_link, ``beams`` over ``vertical``
    (min, max elevation [rad]), ``samples`` over ``horizontal`` (min, max azimuth [rad]), ``range`` (min, max)
    [m], Gaussian range noise ``stddev`` [m]."""

    name: str = "lidar"
    rate: float = 10.0
    position: tuple[float, float, float] = (0.7, 0.0, 1.8)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    beams: int = 16
    vertical: tuple[float, float] = (math.radians(-15.0), math.radians(15.0))
    samples: int = 1875
    horizontal: tuple[float, float] = (-math.pi, math.pi)
    range: tuple[float, float] = (0.1, 130.0)
    stddev: float = 0.01
    kind = "lidar"

    def __post_init__(self) -> None:
        if not (isinstance(self.rate, (int, float)) and math.isfinite(self.rate) and 0 < self.rate <= 100):
            raise UsvError(f"lidar {self.name}: rate must be in (0, 100] Hz, got {self.rate!r}")
        for what, n in (("beams", self.beams), ("samples", self.samples)):
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10_000:
                raise UsvError(f"lidar {self.name}: {what} must be an integer in [1, 10000], got {n!r}")
        low, high = self.range
        if not (math.isfinite(low) and math.isfinite(high) and 0 <= low < high):
            raise UsvError(f"lidar {self.name}: range must be 0 <= min < max [m], got {self.range!r}")
        if not (math.isfinite(self.stddev) and self.stddev >= 0):
            raise UsvError(f"lidar {self.name}: stddev must be >= 0 m, got {self.stddev!r}")

    def directions(self) -> np.ndarray:
        """The (beams, samples, 3) unit ray directions in the sensor frame (module docstring)."""
        return fan(self.vertical, self.beams, self.horizontal, self.samples)

    def elevations(self) -> np.ndarray:
        """The (beams,) elevations ε [rad] of the fan's beams."""
        return _angles(self.vertical, self.beams)

    def azimuths(self) -> np.ndarray:
        """The (samples,) azimuths α [rad] of a beam's samples (0 ahead, positive to port)."""
        return _angles(self.horizontal, self.samples)


def fan(vertical: tuple[float, float], beams: int, horizontal: tuple[float, float], samples: int) -> np.ndarray:
    """(beams, samples, 3) unit vectors (cos ε cos α, cos ε sin α, sin ε) for ``beams`` elevations ε over
    ``vertical`` and ``samples`` azimuths α over ``horizontal`` [rad], both ends included."""
    e, a = np.meshgrid(_angles(vertical, beams), _angles(horizontal, samples), indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)


def _angles(bounds: tuple[float, float], n: int) -> np.ndarray:
    """``n`` angles from ``bounds[0]`` to ``bounds[1]`` (their middle for one), step (max − min)/(n − 1)."""
    low, high = bounds
    return np.array([0.5 * (low + high)]) if n == 1 else low + np.arange(n) * ((high - low) / (n - 1))


#: the angle [rad] added to each bounding cone of :func:`fan_candidates` (besides a sample and a beam each side)
CONE_SLACK = 1e-6


@compiled
def fan_candidates(centres, radii, elevations, azimuth0, azimuth_step, out):
    """Mark in ``out`` (beams, samples) bool (cleared first) every ray of a fan (``elevations`` (beams,) [rad],
    azimuths ``azimuth0 + j · azimuth_step`` [rad]) whose direction lies within the cone, seen from the fan's
    origin, of one of the spheres of ``centres`` (m, 3) [m] (in the fan's frame) and ``radii`` (m,) [m], widened
    by :data:`CONE_SLACK` and one beam and one sample each side; every ray when the origin is inside a sphere
    or a radius is not > 0 (a plane's). A ray unmarked cannot meet any of the spheres."""
    beams, samples = out.shape
    out[:, :] = False
    two_pi = 2.0 * math.pi
    for g in range(centres.shape[0]):
        px, py, pz = centres[g, 0], centres[g, 1], centres[g, 2]
        d = math.sqrt(px * px + py * py + pz * pz)
        rho = radii[g]
        if not rho > 0.0 or d <= rho * (1.0 + 1e-9):
            out[:, :] = True
            return
        theta = math.asin(rho / d) + CONE_SLACK
        elevation = math.asin(min(1.0, max(-1.0, pz / d)))
        azimuth = math.atan2(py, px)
        cos_theta = math.cos(theta)
        for b in range(beams):
            e = elevations[b]
            if abs(e - elevation) > theta:  # outside the cone's elevations: no azimuth of this beam is within
                continue
            # cos(angle to the centre) = cos e cos ε cos Δα + sin e sin ε ≥ cos θ  ⇔  cos Δα ≥ c; a beam or a
            # centre at a pole (cos e cos ε = 0): the azimuth does not matter, every sample of the beam
            denominator = math.cos(e) * math.cos(elevation)
            c = -2.0 if denominator <= 1e-12 else (cos_theta - math.sin(e) * math.sin(elevation)) / denominator
            lo_b, hi_b = max(b - 1, 0), min(b + 1, beams - 1)
            if c <= -1.0 or samples == 1 or azimuth_step <= 0.0:
                out[lo_b : hi_b + 1, :] = True
                continue
            half = math.acos(min(c, 1.0))
            for shift in (-two_pi, 0.0, two_pi):
                first = math.ceil((azimuth + shift - half - azimuth0) / azimuth_step) - 1
                last = math.floor((azimuth + shift + half - azimuth0) / azimuth_step) + 1
                first, last = max(first, 0), min(last, samples - 1)
                if first <= last:
                    out[lo_b : hi_b + 1, first : last + 1] = True


def hits_to_ranges(distances: np.ndarray, geoms: np.ndarray, low: float, high: float) -> np.ndarray:
    """``mj_multiRay``'s distances as ranges [m]: +inf where no geom was hit or the hit lies outside
    [``low``, ``high``]."""
    out = distances.copy()
    out[(geoms < 0) | (out < low) | (out > high)] = math.inf
    return out


#: VRX 2's 16-beam lidar; the 32-beam option
VRX2_LIDAR = LidarSpec()
VRX2_LIDAR_32 = LidarSpec(beams=32, vertical=(-0.186, 0.54), samples=2187)


#: VRX 2's lidar models by their beams (a scenario's ``lidar_beams``)
VRX2_LIDARS = {16: VRX2_LIDAR, 32: VRX2_LIDAR_32}


def lidar_spec(mounts, beams: int = 0) -> LidarSpec:
    """The description's (first) lidar (:class:`~usv_mujoco.description.params.SensorMount` of kind "lidar",
    from ``convert``), else VRX 2's 16-beam one (:data:`VRX2_LIDAR`); ``beams`` 16 or 32: VRX 2's fan of that
    model (its beams, elevations and samples) at that lidar's mount (0: the description's fan)."""
    m = next((m for m in mounts if m.kind == "lidar"), None)
    if m is None:
        spec = VRX2_LIDAR
    else:
        sc = m.scan
        spec = LidarSpec(name=m.name, rate=m.rate, position=tuple(m.position), rpy=tuple(m.rpy),
                         beams=int(sc["beams"]), vertical=(sc["min_vertical"], sc["max_vertical"]),
                         samples=int(sc["samples"]), horizontal=(sc["min_horizontal"], sc["max_horizontal"]),
                         range=(sc["min_range"], sc["max_range"]),
                         stddev=float(m.noise.get("range", {}).get("stddev", 0.0)))  # fmt: skip
    if not beams:
        return spec
    if beams not in VRX2_LIDARS:
        raise UsvError(f"lidar_beams must be 16 or 32 (VRX 2's lidars; 0: the description's), got {beams!r}")
    model = VRX2_LIDARS[beams]
    return replace(spec, beams=model.beams, vertical=model.vertical, samples=model.samples,
                   horizontal=model.horizontal)  # fmt: skip


class Lidar:
    """Scans of ``spec`` on a simulation's model (its objects: :func:`usv_mujoco.world.scene.with_objects`), the
    noise drawn from ``rng``."""

    def __init__(self, spec: LidarSpec, rng: np.random.Generator | None = None) -> None:
        from usv_mujoco.world.scene import OBJECT_GROUP

        self.spec = spec
        self.rng = rng if rng is not None else np.random.default_rng(0)
        #: the (beams · samples, 3) ray directions in the sensor frame, in the order of a scan's flat indices
        self.directions = spec.directions().reshape(-1, 3)
        self._mount = quat_to_mat(euler_zyx_to_quat(*spec.rpy))
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[OBJECT_GROUP] = 1
        n = len(self.directions)
        self._geom = np.zeros(n, dtype=np.int32)
        self._dist = np.zeros(n)
        self._elevations = spec.elevations()
        azimuths = spec.azimuths()
        self._azimuth0 = float(azimuths[0])
        self._azimuth_step = float(azimuths[1] - azimuths[0]) if len(azimuths) > 1 else 0.0
        self._candidates = np.zeros((spec.beams, spec.samples), dtype=np.bool_)
        self._seen: tuple[mujoco.MjModel, np.ndarray] | None = None  # (a model, its seen geoms' ids)
        #: the rays the last scan cast (the candidates of :func:`fan_candidates`; the others miss)
        self.rays_cast = 0

    def origin_and_axes(self, qpos: np.ndarray, qa: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The sensor's origin [m] and its axes (sensor → world rotation) for the free joint at ``qpos[qa]``."""
        rot = quat_to_mat(qpos[qa + 3 : qa + 7])
        return qpos[qa : qa + 3] + rot @ np.asarray(self.spec.position), rot @ self._mount

    def true_ranges(self, model: mujoco.MjModel, data: mujoco.MjData, qa: int = 0) -> np.ndarray:
        """The (beams, samples) ranges [m] without noise (+inf: nothing within the range limits). ``data``'s
        geom poses must be current (after a step or ``mj_forward``)."""
        origin, axes = self.origin_and_axes(data.qpos, qa)
        ranges = np.full(len(self.directions), math.inf)
        cast = self._rays_to_cast(model, data, origin, axes)
        k = self.rays_cast = len(cast)
        if k:
            world = np.ascontiguousarray(self.directions[cast] @ axes.T).reshape(-1)  # rows as the whole fan's
            low, high = self.spec.range
            mujoco.mj_multiRay(model, data, origin, world, self._groups, True, -1, self._geom[:k], self._dist[:k],
                               None, k, high)  # fmt: skip
            ranges[cast] = hits_to_ranges(self._dist[:k], self._geom[:k], low, high)
        return ranges.reshape(self.spec.beams, self.spec.samples)

    def _rays_to_cast(self, model, data, origin: np.ndarray, axes: np.ndarray) -> np.ndarray:
        """The flat indices of the rays that can reach a seen geom's bounding sphere (:func:`fan_candidates`)."""
        seen = self.seen_geoms(model)
        if not len(seen):
            return seen
        centres = np.ascontiguousarray((data.geom_xpos[seen] - origin) @ axes)  # in the sensor's frame
        fan_candidates(centres, np.ascontiguousarray(model.geom_rbound[seen]), self._elevations, self._azimuth0,
                       self._azimuth_step, self._candidates)  # fmt: skip
        return np.flatnonzero(self._candidates)

    def seen_geoms(self, model: mujoco.MjModel) -> np.ndarray:
        """The ids of the geoms the lidar can see in ``model`` (those of the objects' geom group; found once
        per model)."""
        if self._seen is None or self._seen[0] is not model:
            from usv_mujoco.world.scene import OBJECT_GROUP

            self._seen = (model, np.flatnonzero(model.geom_group == OBJECT_GROUP))
        return self._seen[1]

    def scan(self, model: mujoco.MjModel, data: mujoco.MjData, qa: int = 0) -> np.ndarray:
        """One scan: :meth:`true_ranges` with the noise added to every hit."""
        ranges = self.true_ranges(model, data, qa)
        hit = np.isfinite(ranges)
        if self.spec.stddev > 0:
            ranges[hit] += self.spec.stddev * self.rng.standard_normal(int(hit.sum()))
        return ranges

    def points(self, ranges: np.ndarray) -> np.ndarray:
        """The (k, 3) points [m] of a scan's hits in the sensor frame (what a PointCloud2 carries)."""
        flat = ranges.reshape(-1)
        hit = np.isfinite(flat)
        return self.directions[hit] * flat[hit, None]


class LidarScan(NamedTuple):
    """A scan as a controller reads it (VRX's PointCloud2): time ``t`` [s], the sensor's ``name``, ``kind``
    ("lidar") and ``points``, the hits' (k, 3) positions [m] in the sensor frame."""

    t: float
    name: str
    kind: str
    points: np.ndarray


class LidarRecorder:
    """A run's lidar: a scan of ``lidar`` on ``sim`` every period (the first one period after the start), kept
    compact (the hits only) and written as ``lidar/scan_NNNNNN.npz`` (:meth:`write`).

    A periodic sampler of the step loop (:class:`usv_mujoco.runs.drivers.Observed`): :meth:`steps_to_next`
    says how many physics steps until its next scan is due, :meth:`after_step` scans when one is due. Stepped
    in Python a scan is taken after the first step at or after its time; in the compiled loop at the end of the
    control period that step falls in: the same steps whenever the lidar's period is a whole number of control
    periods (VRX's 10 Hz at 50 Hz control: every fifth period).
    """

    def __init__(self, lidar: Lidar, sim, keep: int | None = None) -> None:
        """``keep``: how many of the latest scans are kept (None: every one, for :meth:`write`; the viewer keeps
        one)."""
        from usv_mujoco.sim_time import Ticks

        self.lidar, self.sim, self.keep = lidar, sim, keep
        self.ticks = Ticks(sim.time, 1.0 / lidar.spec.rate)
        #: per scan: (t [s], the sensor's origin [m] and axes, the hits' flat indices, their ranges [m])
        self.scans: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def steps_to_next(self, sim) -> int:
        """Physics steps until the next scan is due (0: now)."""
        return self.ticks.steps_to_next(sim.time, sim.dt)

    def after_step(self, sim) -> None:
        if not self.ticks.due(sim.time):
            return
        ranges = self.lidar.scan(sim.model, sim.data, sim.qpos_address).reshape(-1)
        hit = np.flatnonzero(np.isfinite(ranges)).astype(np.int32)
        origin, axes = self.lidar.origin_and_axes(sim.data.qpos, sim.qpos_address)
        self.scans.append((float(sim.time), origin, axes, hit, ranges[hit].astype(np.float32)))
        if self.keep is not None and len(self.scans) > self.keep:
            del self.scans[: len(self.scans) - self.keep]

    def latest(self) -> LidarScan | None:
        """The last scan as a :class:`LidarScan` (None before the first)."""
        if not self.scans:
            return None
        t, _, _, hit, ranges = self.scans[-1]
        return LidarScan(t, self.lidar.spec.name, "lidar", self._points(hit, ranges))

    def latest_world(self) -> np.ndarray | None:
        """The last scan's hits (n, 3) in world ENU [m], placed with the sensor's pose at the scan (None before
        the first)."""
        if not self.scans:
            return None
        _, origin, axes, hit, ranges = self.scans[-1]
        return origin + self._points(hit, ranges) @ np.asarray(axes).T

    def _points(self, hit: np.ndarray, ranges: np.ndarray) -> np.ndarray:
        """A scan's (n, 3) hits in the sensor frame [m] from their flat indices and ranges."""
        return self.lidar.directions[hit] * ranges[:, None].astype(float)

    def clouds(self) -> list[tuple[float, str, np.ndarray]]:
        """Every scan as (t [s], the lidar's name, its (n, 3) hits in the sensor frame [m])."""
        return [(t, self.lidar.spec.name, self._points(hit, ranges)) for t, _, _, hit, ranges in self.scans]

    def write(self, out) -> int:
        """Every scan as ``out/lidar/scan_NNNNNN.npz`` (:func:`load_scan` reads one back), as one set of files
        (:func:`usv_mujoco.io.output.write_files`), an earlier run's further scans there removed; the number
        written."""
        import io
        from pathlib import Path

        from usv_mujoco.io.output import write_files

        out, spec = Path(out), self.lidar.spec
        contents = {}
        for i, (t, origin, axes, hit, ranges) in enumerate(self.scans):
            buf = io.BytesIO()
            np.savez(
                buf,
                t=t,
                beams=spec.beams,
                samples=spec.samples,
                vertical=np.array(spec.vertical),
                horizontal=np.array(spec.horizontal),
                origin=origin,
                axes=axes,
                index=hit,
                range=ranges,
            )
            contents[out / "lidar" / f"scan_{i:06d}.npz"] = buf.getvalue()
        write_files(out, contents)
        for stale in sorted((out / "lidar").glob("scan_*.npz")):  # an earlier run's scans past this run's last
            if stale not in contents:
                stale.unlink()
        return len(contents)


def load_scan(path) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(t [s], ranges (beams, samples) [m] with +inf where nothing was hit, the sensor's origin [m], its axes
    (sensor → world)) of a ``lidar/scan_NNNNNN.npz``."""
    with np.load(path) as z:
        ranges = np.full(int(z["beams"]) * int(z["samples"]), math.inf, dtype=np.float32)
        ranges[z["index"]] = z["range"]
        return float(z["t"]), ranges.reshape(int(z["beams"]), int(z["samples"])), z["origin"], z["axes"]
