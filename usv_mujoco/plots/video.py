"""A run's log replayed into a video: MP4 (H.264 through ``imageio-ffmpeg``, which ships its own ffmpeg) or GIF.

The run's folder has ``log.csv`` and ``scenario.toml`` (every ``usv-mujoco
run`` writes both): the scenario gives the vessel, the log its pose over time.
Each frame puts the hull at the pose interpolated at the frame's time
(positions linearly, angles unwrapped) and renders it through MuJoCo's
offscreen renderer (:mod:`usv_mujoco.plots.offscreen`: headless with
``MUJOCO_GL=egl`` or ``osmesa``), following the hull with the chosen camera,
on the water (in waves the moving surface of the run's own wave field,
:func:`water_of`), with the scenario's objects in the water (where they were placed, or where the log's
``<name>_x``, ``_y``, ``_z`` put them: a task's animals, its projectile), the track so far drawn on the
water, and the
:class:`Stamp` (the run's title, the frame's time, speed and heading) across
its top. Frame k shows t = k · speed / fps [s]; there are
floor(duration · fps / speed) + 1 frames.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["FORMATS", "render_video"]

#: file suffix → what is written
FORMATS = {".mp4": "H.264 MP4", ".gif": "animated GIF"}
#: most frames a GIF may hold (every frame is kept in memory until written)
#: most frames of an MP4 (a day of 30 fps video)
MAX_VIDEO_FRAMES = 30 * 86400
MAX_GIF_FRAMES = 1500


def _poses(log: dict[str, np.ndarray], times: np.ndarray) -> np.ndarray:
    """(n, 7) free-joint qpos (position, quaternion w, x, y, z) of base_link at ``times`` [s]."""
    from usv_mujoco.physics.frames import euler_zyx_to_quat

    t = log["t"]
    pos = [np.interp(times, t, log[k]) for k in ("x", "y", "z")]
    angles = [np.interp(times, t, np.unwrap(log[k])) for k in ("roll", "pitch", "yaw")]
    out = np.empty((len(times), 7))
    out[:, 0], out[:, 1], out[:, 2] = pos
    for i, (roll, pitch, yaw) in enumerate(zip(*angles)):
        out[i, 3:] = euler_zyx_to_quat(roll, pitch, yaw)
    return out


def render_video(run_dir: str | Path, out: str | Path | None = None, fps: float = 30.0, camera: str = "chase",
                 width: int = 640, height: int = 480, speed: float = 1.0,
                 progress: Callable[[float, float], None] | None = None) -> Path:  # fmt: skip
    """Write the video of the run in ``run_dir``; its path.

    Args:
        run_dir: a run's output folder (``log.csv``, ``scenario.toml``).
        out: the video's path, ``.mp4`` or ``.gif`` (default ``run_dir/run.mp4``).
        fps: frames per second of the video, in (0, 120].
        camera: ``chase``, ``top`` or ``side`` (:data:`usv_mujoco.plots.offscreen.CAMERAS`).
        width, height: frame size [px], 64 to 3840 (an MP4's are rounded up to a multiple of 16).
        speed: simulated seconds per video second, in (0, 100].
        progress: ``f(t, duration)`` after each frame: how far into the run it is [s], of how long [s].

    Raises:
        UsvError: a folder without a run, a bad option, no offscreen OpenGL, a write that fails.
    """
    from usv_mujoco.physics.fleet import Fleet
    from usv_mujoco.plots.offscreen import CAMERAS, FrameRenderer
    from usv_mujoco.runs.scenario import Scenario

    run_dir = Path(run_dir)
    path = Path(out) if out is not None else run_dir / "run.mp4"
    if path.suffix.lower() not in FORMATS:
        raise UsvError(f"video file must end in {' or '.join(FORMATS)}, got {path.name!r}")
    if not (isinstance(fps, (int, float)) and 1.0 <= fps <= 120.0):  # below 1 fps ffmpeg and GIF timing fail
        raise UsvError(f"fps must be in [1, 120], got {fps!r}")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and 0.0 < speed <= 100.0):
        raise UsvError(f"speed must be in (0, 100], got {speed!r}")
    for name, value in (("width", width), ("height", height)):
        if not (isinstance(value, int) and 64 <= value <= 3840):
            raise UsvError(f"{name} must be an integer number of pixels in [64, 3840], got {value!r}")
    if camera not in CAMERAS:
        raise UsvError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
    if not (run_dir / "log.csv").is_file() or not (run_dir / "scenario.toml").is_file():
        raise UsvError(f"{run_dir} is not a run's folder: it needs the log.csv and scenario.toml that "
                       f"usv-mujoco run writes")  # fmt: skip
    log = read_pose_log(run_dir / "log.csv")
    scenario = Scenario.load(run_dir / "scenario.toml")
    t0, t1 = float(log["t"][0]), float(log["t"][-1])
    frames = (t1 - t0) * fps / speed  # before it becomes an integer: --speed 1e-300 asks for 1e300 frames
    limit = MAX_GIF_FRAMES if path.suffix.lower() == ".gif" else MAX_VIDEO_FRAMES
    if not frames < limit:
        raise UsvError(
            f"{frames:.3g} frames of {path.suffix[1:].upper()} are too many (at most {limit}); "
            f"{'use .mp4, ' if path.suffix.lower() == '.gif' else ''}a lower --fps or a higher --speed"
        )
    count = int(math.floor(frames + 1e-9)) + 1
    times = t0 + np.arange(count) * speed / fps
    poses = _poses(log, times)
    if path.suffix.lower() == ".mp4":
        width, height = (16 * math.ceil(v / 16) for v in (width, height))
    from usv_mujoco.description.load import load_vessel

    vessel = load_vessel(scenario.vessel.model, scenario.vessel.package_paths, scenario.vessel.xacro_args)
    fleet = Fleet(1, vessel)
    renderer = FrameRenderer(fleet, width, height, camera, waves=water_of(scenario), objects=scenario.objects)
    trail_x, trail_y = log["x"], log["y"]
    from usv_mujoco.plots.run import describe_run

    stamp = Stamp(describe_run(scenario, vessel.params), log, (width, height))
    try:
        frames = _frames(fleet, renderer, poses, times, log["t"], trail_x, trail_y, progress, stamp,
                         _object_tracks(log, scenario.objects))  # fmt: skip
        return _write(path, frames, fps, (width, height))
    finally:
        renderer.close()


def water_of(scenario):
    """The wave field of the run of ``scenario`` (the one its Simulation drew its phases for, from its seed:
    :func:`usv_mujoco.physics.simulation.wave_field_for`), or None in calm water."""
    from usv_mujoco.physics.simulation import wave_field_for

    env = scenario.environment
    return wave_field_for(env.waves, env.seed)


class Stamp:
    """The text on every frame, in a band across its top: the run's title (model, scenario, environment:
    :func:`usv_mujoco.plots.run.describe_run`), and under it the frame's time [s], surge speed [m/s] and
    heading [deg, towards, ENU counter-clockwise from east], read off the log at the frame's time."""

    def __init__(self, title: str, log: dict[str, np.ndarray], size: tuple[int, int]) -> None:
        from PIL import ImageFont

        from usv_mujoco.plots.run import wrap_title

        width, height = size
        self.px = max(9, min(round(height / 30), round(width / 50)))  # font size [px]
        self.font = ImageFont.load_default(size=self.px)
        chars = max(20, int(width / (0.55 * self.px)))  # characters a line holds, about
        self.title = wrap_title("", title, width=chars).split("\n")[1:]
        self.t, self.u, self.yaw = log["t"], log["u"] if "u" in log else None, np.unwrap(log["yaw"])
        self.title_mask: Any = None  # a PIL image of the title's lines, drawn at the first frame

    def caption(self, t: float) -> str:
        """``t = 12.40 s · surge 1.48 m/s · heading 35° (ENU, counter-clockwise from east)`` at time t [s]."""
        from usv_mujoco.plots.run import DIRECTIONS

        heading = math.degrees(float(np.interp(t, self.t, self.yaw))) % 360
        speed = "" if self.u is None else f" · surge {float(np.interp(t, self.t, self.u)):.2f} m/s"
        return f"t = {t:.2f} s{speed} · heading {heading:.0f}° {DIRECTIONS}"

    def lines(self, t: float) -> list[str]:
        return [*self.title, self.caption(t)]

    def __call__(self, frame: np.ndarray, t: float) -> np.ndarray:
        """``frame`` (height, width, 3) uint8 with the text of time t [s] drawn on it, white on a dark band
        (the title's pixels drawn once, the caption's each frame)."""
        from PIL import Image, ImageDraw

        step = round(1.25 * self.px)
        band = 4 + step * (len(self.title) + 1)
        if self.title_mask is None or self.title_mask.size != (frame.shape[1], band):
            title = Image.new("L", (frame.shape[1], band), 0)
            for k, line in enumerate(self.title):
                ImageDraw.Draw(title).text((4, 2 + step * k), line, font=self.font, fill=255)
            self.title_mask = title
        mask = self.title_mask.copy()
        ImageDraw.Draw(mask).text((4, 2 + step * len(self.title)), self.caption(t), font=self.font, fill=255)
        ink = np.asarray(mask, np.float32)[..., None] / 255.0
        out = frame.copy()
        out[:band] = (out[:band] * (1.0 - BAND_SHADE) * (1.0 - ink) + 255.0 * ink).astype(np.uint8)
        return out


#: how much the band under a frame's text darkens it (0: not at all, 1: black)
BAND_SHADE = 0.47


def _object_tracks(log: dict[str, np.ndarray], objects) -> dict[str, tuple[np.ndarray, ...]]:
    """The logged positions of the objects that move (a task logs ``<name>_x``, ``_y``, ``_z`` [m]: the animals,
    the projectile), by object name."""
    return {o.name: tuple(log[f"{o.name}_{c}"] for c in "xyz") for o in objects
            if all(f"{o.name}_{c}" in log for c in "xyz")}  # fmt: skip


def _frames(fleet, renderer, poses, times, t_log, trail_x, trail_y, progress, stamp=None, tracks=None):
    """The frames, one at a time (a generator: a long MP4 is never held in memory), each with its ``stamp``.

    Each frame's trail is the logged track up to its time and then the vessel's position: a view of one
    (rows + 1, 2) buffer whose row ``upto`` holds the position for that frame only (no copy per frame).
    """
    qpos = fleet.qpos(0)
    track = np.empty((len(trail_x) + 1, 2))
    track[:-1, 0], track[:-1, 1] = trail_x, trail_y
    for pose, t in zip(poses, times):
        qpos[:] = pose
        upto = int(np.searchsorted(t_log, t, side="right"))
        logged = track[upto].copy()
        track[upto] = pose[0], pose[1]
        moved = {name: tuple(float(np.interp(t, t_log, c)) for c in xyz) for name, xyz in (tracks or {}).items()}
        frame = renderer.frame(0, track[: upto + 1], t=float(t), moved=moved)
        track[upto] = logged
        yield frame if stamp is None else stamp(frame, float(t))
        if progress is not None:
            progress(float(t - times[0]), float(t_log[-1] - t_log[0]))


def _write(path: Path, frames, fps: float, size: tuple[int, int]) -> Path:
    """Through the one output writer: the encoder writes the temporary file, renamed into place at the end."""
    from usv_mujoco.io.output import AtomicFile

    try:
        target = AtomicFile(path)
    except OSError as exc:
        raise UsvError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        if path.suffix.lower() == ".gif":
            from PIL import Image

            # each frame's own palette by octree: a few pixels of a colour (the yellow trail beside the text's
            # greys) keep their colour, which median cut merges into a common one
            images = [Image.fromarray(f).quantize(256, method=Image.Quantize.FASTOCTREE) for f in frames]
            gif = target.file  # open until commit
            images[0].save(gif, format="GIF", save_all=True, append_images=images[1:],  # type: ignore[arg-type]
                           duration=round(1000.0 / fps), loop=0)  # fmt: skip
        else:
            import imageio_ffmpeg

            # ffmpeg writes the temporary file by name (the same inode target holds open, fsynced on commit)
            writer = imageio_ffmpeg.write_frames(str(target.temporary), size, fps=fps, codec="libx264",
                                                 quality=7, macro_block_size=16, ffmpeg_log_level="error",
                                                 output_params=["-f", "mp4", "-y"])  # fmt: skip
            writer.send(None)
            try:
                for frame in frames:
                    writer.send(np.ascontiguousarray(frame))
            finally:
                writer.close()
            check_mp4(target.temporary)  # ffmpeg's failure at close (a full disk) is not reported: read its file
        return target.commit()
    except BaseException as exc:
        target.discard()
        if isinstance(exc, OSError):
            raise UsvError(f"cannot write {path}: {exc.strerror or exc}") from None
        if isinstance(exc, RuntimeError):  # imageio-ffmpeg: the encoder failed or is missing
            raise UsvError(f"the video encoder failed writing {path}: {exc}") from None
        raise


def read_pose_log(path: Path) -> dict[str, np.ndarray]:
    """The columns of a run's ``log.csv`` that a video draws, checked: t, x, y, z, roll, pitch, yaw present,
    two rows at least, every value finite, the times increasing (a header alone or a NaN pose used to end in
    an internal error)."""
    from usv_mujoco.runs.log import read_csv

    try:
        log = read_csv(path)
    except (OSError, ValueError) as exc:
        raise UsvError(f"cannot read {path}: {exc}") from None
    missing = [k for k in POSE_COLUMNS if k not in log]
    if missing or len(log.get("t", ())) < 2:
        raise UsvError(f"{path} needs t, x, y, z, roll, pitch, yaw and two rows at least"
                       + (f" (no {', '.join(missing)})" if missing else ""))  # fmt: skip
    for k in POSE_COLUMNS:
        bad = np.flatnonzero(~np.isfinite(log[k]))
        if bad.size:
            raise UsvError(f"{path}: {k} is not a finite number in row {bad[0] + 1} (of {bad.size}): a pose that "
                           "cannot be drawn")  # fmt: skip
    if np.any(np.diff(log["t"]) <= 0):
        raise UsvError(f"{path}: its times t must increase from row to row")
    return log


#: the log columns a frame's pose is drawn from
POSE_COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw")


def check_mp4(path: Path) -> None:
    """Raise OSError (ENOSPC-like, naming ``path``) unless the file is a whole MP4: its top-level boxes fill
    the file exactly and hold ``ftyp``, ``mdat`` and ``moov`` (ffmpeg writes ``moov`` last: a write cut short by
    a full disk or a file-size limit leaves a box running past the end, or no ``moov``). The encoder's exit at
    close is not reported by imageio-ffmpeg, so the file it left is read before it takes its final name."""
    import errno
    import struct

    size, offset, kinds = path.stat().st_size, 0, set()
    with open(path, "rb") as fh:
        while offset < size:
            fh.seek(offset)
            head = fh.read(16)
            if len(head) < 8:
                break
            length, kind = struct.unpack(">I4s", head[:8])
            if length == 1 and len(head) == 16:
                length = struct.unpack(">Q", head[8:16])[0]
            elif length == 0:
                length = size - offset
            if length < 8:
                break
            kinds.add(kind)
            offset += length
    if offset != size or not {b"ftyp", b"mdat", b"moov"} <= kinds:
        raise OSError(errno.EIO, "the encoder left an incomplete MP4 (a full disk or a file-size limit?)", str(path))


def write_video(run_dir: Path, out=None, progress: bool = True, **options) -> Path:
    """The video of a run folder, with progress on stderr for long ones (``render``, ``run --video``): how far
    into the run the frames are, and how fast against real time they are made."""
    from usv_mujoco.io.status_line import Progress

    bars: list[Progress] = []

    def report(t: float, duration: float) -> None:
        if not bars:
            bars.append(Progress(total=duration, enabled=progress))
        bars[0].update(t)

    try:
        return render_video(run_dir, out, progress=report, **options)
    finally:
        for bar in bars:
            bar.close()
