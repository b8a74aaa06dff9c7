"""Cameras: images of the vessel's world through MuJoCo's offscreen renderer (``MUJOCO_GL=egl`` without a screen).

VRX's WAM-V carries three cameras (``wamv_camera.xacro``, VRX_TASKS_MORE.md §7): 1280 x 720 R8G8B8, an 80°
horizontal field of view (f_x = f_y = 640 / tan 40° = 762.7 px, 50.5° vertical), clip 0.05-400 m, 30 Hz,
Gaussian noise σ 0.007 added to every pixel's intensities on [0, 1]: front left and front right at
(0.75, ±0.10, 1.5) m pitched 15° down, middle right at (0.5, −0.45, 1.5) m looking to starboard. They are
read from the description like the IMU (``<sensor type="camera">``, :func:`camera_specs`); a description
without any gets VRX 2's (:data:`VRX2_CAMERAS`).

A camera looks along its mount's x axis, its image's right along −y and up along z (gz's camera frame); a
point at (x, y, z) in that frame is at pixel column u = c_x − f y / x, row v = c_y − f z / x (from the top
left), with c = ((W − 1)/2, (H − 1)/2) and f = (W/2) / tan(fov/2) (:meth:`CameraSpec.project`). MuJoCo
renders it as a camera fixed to the hull body (:func:`mujoco_camera`, added by
:func:`usv_mujoco.world.scene.with_objects`: its −z along the mount's x, its y along z), with the vertical
field of view of that focal length. Software rendering is slow (about 0.1 s a
1280 x 720 frame on 2 cores), so cameras are off by default and a scenario asks for them at its own rate
(``camera_rate``): :class:`CameraRecorder` writes ``camera/<name>/frame_NNNNNN.png``.

Units SI; body FLU; angles [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = [
    "VRX2_CAMERAS",
    "Camera",
    "CameraFrame",
    "CameraRecorder",
    "CameraSpec",
    "MujocoCamera",
    "camera_specs",
    "mujoco_camera",
]


@dataclass(frozen=True)
class CameraSpec:
    """A camera: its ``name``, ``rate`` [Hz], mount ``position`` [m] / ``rpy`` [rad] on base_link, ``width`` x
    ``height`` [px], ``horizontal_fov`` [rad], clip ``near`` / ``far`` [m], Gaussian pixel noise ``stddev`` (on
    intensities in [0, 1])."""

    name: str = "camera"
    rate: float = 30.0
    position: tuple[float, float, float] = (0.75, 0.1, 1.5)
    rpy: tuple[float, float, float] = (0.0, math.radians(15.0), 0.0)
    width: int = 1280
    height: int = 720
    horizontal_fov: float = 1.3962634
    near: float = 0.05
    far: float = 400.0
    stddev: float = 0.007
    kind = "camera"

    def __post_init__(self) -> None:
        for what, n in (("width", self.width), ("height", self.height)):
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 8192:
                raise UsvError(f"camera {self.name}: {what} must be an integer in [1, 8192] px, got {n!r}")
        if not (isinstance(self.horizontal_fov, (int, float)) and 0 < self.horizontal_fov < math.pi):
            raise UsvError(f"camera {self.name}: horizontal_fov must be in (0, pi) rad, got {self.horizontal_fov!r}")
        if not (0 < self.near < self.far and math.isfinite(self.far)):
            raise UsvError(f"camera {self.name}: clip must be 0 < near < far [m], got {self.near!r}, {self.far!r}")
        if not (math.isfinite(self.stddev) and self.stddev >= 0):
            raise UsvError(f"camera {self.name}: stddev must be >= 0, got {self.stddev!r}")

    @property
    def focal(self) -> float:
        """The focal length [px]: (W/2) / tan(fov/2)."""
        return self.width / 2.0 / math.tan(self.horizontal_fov / 2.0)

    @property
    def vertical_fov(self) -> float:
        """The vertical field of view [rad] of the same focal length."""
        return 2.0 * math.atan(self.height / 2.0 / self.focal)

    def mount(self) -> np.ndarray:
        """The camera's axes in base_link (3 x 3: columns its x, y, z; ZYX roll, pitch, yaw)."""
        from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat

        return quat_to_mat(euler_zyx_to_quat(*self.rpy))

    def project(self, point_body) -> tuple[float, float] | None:
        """The pixel (column u, row v) of a point in base_link axes [m] (module docstring); None behind it."""
        x, y, z = self.mount().T @ (np.asarray(point_body, float) - np.asarray(self.position, float))
        if x <= 0.0:
            return None
        return (self.width - 1) / 2.0 - self.focal * y / x, (self.height - 1) / 2.0 - self.focal * z / x


def _vrx2(name: str, x: float, y: float, yaw: float) -> CameraSpec:
    return CameraSpec(name=name, position=(x, y, 1.5), rpy=(0.0, math.pi / 12.0, yaw))


#: VRX 2's three cameras (as the description's parse names them: front left, front right, middle right)
VRX2_CAMERAS = (_vrx2("camera", 0.75, 0.1, 0.0), _vrx2("camera_2", 0.75, -0.1, 0.0),
                _vrx2("camera_3", 0.5, -0.45, -math.pi / 2.0))  # fmt: skip


def camera_specs(mounts) -> tuple[CameraSpec, ...]:
    """The description's cameras (:class:`~usv_mujoco.description.params.SensorMount` of kind "camera"), else
    VRX 2's three (:data:`VRX2_CAMERAS`)."""
    found = tuple(CameraSpec(name=m.name, rate=m.rate, position=tuple(m.position), rpy=tuple(m.rpy),
                             width=int(m.image["width"]), height=int(m.image["height"]),
                             horizontal_fov=float(m.image["horizontal_fov"]), near=float(m.image["near"]),
                             far=float(m.image["far"]), stddev=float(m.noise.get("pixel", {}).get("stddev", 0.0)))
                  for m in mounts if m.kind == "camera")  # fmt: skip
    return found or VRX2_CAMERAS


class MujocoCamera(NamedTuple):
    """A camera as MuJoCo places it on the hull body (:func:`usv_mujoco.world.scene.with_objects`): its element's
    ``name``, ``position`` [m], ``quat``, vertical field of view ``fovy`` [deg], and the image size [px] and clip
    planes [m] its offscreen buffer needs."""

    name: str
    position: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    fovy: float
    width: int
    height: int
    near: float
    far: float


def mujoco_camera(c: CameraSpec) -> MujocoCamera:
    """``c`` as a MuJoCo camera on the hull body: its x right (gz's −y), its y up (z), looking along its −z
    (gz's x)."""
    from usv_mujoco.physics.frames import mat_to_quat

    axes = c.mount()
    frame = np.column_stack([-axes[:, 1], axes[:, 2], -axes[:, 0]])
    w, x, y, z = (float(v) for v in mat_to_quat(frame))
    px, py, pz = (float(v) for v in c.position)
    return MujocoCamera(f"camera_{c.name}", (px, py, pz), (w, x, y, z), math.degrees(c.vertical_fov), c.width,
                        c.height, c.near, c.far)  # fmt: skip


#: the geom group of the objects in the water (:data:`usv_mujoco.world.scene.OBJECT_GROUP`), drawn too
OBJECTS_SEEN = 5


class Camera:
    """Images of ``spec`` on a simulation's model (:func:`with_cameras`), the pixel noise drawn from ``rng``."""

    def __init__(self, spec: CameraSpec, model, rng: np.random.Generator | None = None) -> None:
        import mujoco

        self.spec = spec
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, f"camera_{spec.name}")
        if self.camera_id < 0:
            raise UsvError(f"camera {spec.name}: the model has no camera_{spec.name} (with_objects adds it)")
        self.option = mujoco.MjvOption()  # MuJoCo's default groups (the visuals, the water) and the objects'
        self.option.geomgroup[OBJECTS_SEEN] = 1
        try:
            self.renderer = mujoco.Renderer(model, spec.height, spec.width)
        except Exception as exc:  # noqa: BLE001 - no OpenGL: say how to get one
            raise UsvError(
                f"cannot render the cameras offscreen ({type(exc).__name__}: {exc}); on a machine "
                "without a display set MUJOCO_GL=egl (or osmesa) before starting Python"
            ) from None

    def image(self, data) -> np.ndarray:
        """The (height, width, 3) uint8 image of the state in ``data``, with the pixel noise."""
        self.renderer.update_scene(data, camera=self.camera_id, scene_option=self.option)
        clean = self.renderer.render()
        if self.spec.stddev <= 0.0:
            return clean.copy()
        noisy = clean / 255.0 + self.rng.normal(0.0, self.spec.stddev, clean.shape)
        return np.rint(np.clip(noisy, 0.0, 1.0) * 255.0).astype(np.uint8)

    def close(self) -> None:
        self.renderer.close()


class CameraFrame(NamedTuple):
    """A camera's image at time ``t`` [s] (a reading: ``name``, ``kind`` "camera"), (height, width, 3) uint8."""

    t: float
    name: str
    kind: str
    image: np.ndarray


class CameraRecorder:
    """A run's cameras: an image of each every ``1 / rate`` s (the first one period after the start), or (``rate``
    None) of those asked for (:meth:`capture`) at the end of the control period they were asked in; kept and
    written as ``camera/<name>/frame_NNNNNN.png`` (:meth:`write`). A periodic sampler of the step loop
    (:class:`usv_mujoco.runs.drivers.Observed`), like the lidar."""

    def __init__(self, cameras, sim, rate: float | None) -> None:
        from usv_mujoco.sim_time import Ticks

        if rate is not None and not (isinstance(rate, (int, float)) and math.isfinite(rate) and 0 < rate <= 60):
            raise UsvError(f"camera_rate must be in (0, 60] Hz, got {rate!r}")
        self.cameras = tuple(cameras)
        self.ticks = Ticks(sim.time, 1.0 / rate) if rate is not None else None
        self.asked: set[str] = set()
        #: per image: (t [s], camera name, the image)
        self.frames: list[tuple[float, str, np.ndarray]] = []

    def capture(self, name: str) -> None:
        """Ask for an image of camera ``name`` (triggered cameras): taken at the end of this control period."""
        names = [c.spec.name for c in self.cameras]
        if name not in names:
            raise UsvError(f"no camera {name!r}; the vessel's cameras: {', '.join(names)}")
        self.asked.add(name)

    def steps_to_next(self, sim) -> int:
        if self.ticks is None:
            return 1 if self.asked else 1_000_000_000  # asked: at the end of this period
        return self.ticks.steps_to_next(sim.time, sim.dt)

    def after_step(self, sim) -> None:
        if self.ticks is None:
            for camera in self.cameras:
                if camera.spec.name in self.asked:
                    self.frames.append((float(sim.time), camera.spec.name, camera.image(sim.data)))
            self.asked.clear()
            return
        if not self.ticks.due(sim.time):
            return
        for camera in self.cameras:
            self.frames.append((float(sim.time), camera.spec.name, camera.image(sim.data)))

    def feeds(self) -> tuple:
        """A feed per camera (its ``latest()`` :class:`CameraFrame`) for a controller's readings."""
        return tuple(_Feed(self, c.spec.name) for c in self.cameras)

    def latest(self, name: str) -> CameraFrame | None:
        """The last image of camera ``name``, or None."""
        return next((CameraFrame(t, n, "camera", image) for t, n, image in reversed(self.frames) if n == name), None)

    def write(self, out) -> int:
        """Every image as ``out/camera/<name>/frame_NNNNNN.png``, one set of files; the number written."""
        import io
        from pathlib import Path

        from PIL import Image

        from usv_mujoco.io.output import write_files

        out = Path(out)
        counts: dict[str, int] = {}
        contents = {}
        for _, name, image in self.frames:
            i = counts.get(name, 0)
            counts[name] = i + 1
            buf = io.BytesIO()
            Image.fromarray(image).save(buf, format="PNG")
            contents[out / "camera" / name / f"frame_{i:06d}.png"] = buf.getvalue()
        write_files(out, contents)
        return len(contents)

    def close(self) -> None:
        for camera in self.cameras:
            camera.close()


class _Feed:
    """One camera of a recorder as a controller's reading (``latest()``)."""

    def __init__(self, recorder: CameraRecorder, name: str) -> None:
        self.recorder, self.name = recorder, name

    def latest(self) -> CameraFrame | None:
        return self.recorder.latest(self.name)
