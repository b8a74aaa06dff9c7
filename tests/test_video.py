"""A run replayed into a video: the decoded MP4/GIF has one frame per 1/fps of the run (at the speed asked
for), the hull is in view from every camera, and bad requests are one clear line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.errors import UsvError

WATER_MAX = 150  # a pixel of water or its shade has a channel below this; the white/grey hull has none


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A 4 s turn (the trail curves), written by usv-mujoco run."""
    from usv_mujoco import __main__ as cli

    out = tmp_path_factory.mktemp("video") / "run"
    argv = ["run", "--speed", "1.5", "--heading", "40", "--duration", "4", "--no-plots", "--no-progress"]
    assert cli.command_line([*argv, "--out", str(out)]) == 0
    return out


def render(run_dir: Path, out: Path, **options) -> Path:
    from usv_mujoco.plots.video import render_video

    try:
        return render_video(run_dir, out, **options)
    except UsvError as exc:
        if "cannot render offscreen" in str(exc):
            pytest.skip(f"no offscreen OpenGL here: {exc}")
        raise


def decode(path: Path) -> list[np.ndarray]:
    if path.suffix == ".gif":
        from PIL import Image, ImageSequence

        return [np.array(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(path))]
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]


def hull_pixels(frame: np.ndarray) -> float:
    """The fraction of the frame's central third that is hull-bright (every channel above WATER_MAX)."""
    h, w, _ = frame.shape
    centre = frame[h // 3 : 2 * h // 3, w // 3 : 2 * w // 3]
    return float(np.mean(np.all(centre > WATER_MAX, axis=2)))


@pytest.mark.parametrize("camera", ["chase", "top", "side"])
def test_the_mp4_has_a_frame_per_step_and_the_hull_in_view(run_dir, tmp_path, camera):
    path = render(run_dir, tmp_path / f"{camera}.mp4", fps=5.0, camera=camera, width=160, height=120, speed=2.0)
    frames = decode(path)
    assert len(frames) == math.floor(4.0 * 5.0 / 2.0) + 1  # 4 s at 2x, 5 fps: t = 0, 0.4, ..., 4.0
    assert frames[0].shape == (128, 160, 3)  # 120 rounded up to a multiple of 16 for H.264
    assert all(hull_pixels(f) > 0.01 for f in frames), [hull_pixels(f) for f in frames]
    h, w, _ = frames[-1].shape
    bottom_corners = np.r_[
        frames[-1][-h // 6 :, : w // 6].reshape(-1, 3), frames[-1][-h // 6 :, -w // 6 :].reshape(-1, 3)
    ]
    assert np.mean(np.all(bottom_corners > WATER_MAX, axis=1)) < 0.01  # water there, not hull


def test_a_gif_too_and_the_trail_is_drawn(run_dir, tmp_path):
    path = render(run_dir, tmp_path / "run.gif", fps=2.0, camera="top", width=160, height=120)
    frames = decode(path)
    assert len(frames) == 9 and frames[0].shape == (120, 160, 3)
    yellow = [np.mean((f[..., 0] > 180) & (f[..., 1] > 150) & (f[..., 2] < 110)) for f in frames]
    assert yellow[0] == 0.0 and yellow[-1] > 2e-4  # no track at t = 0; the 6 m so far at the end


def test_run_video_writes_run_mp4(tmp_path):
    from usv_mujoco import __main__ as cli

    out = tmp_path / "v"
    status = cli.command_line(["run", "--speed", "1", "--duration", "1", "--video", "--no-plots", "--no-progress",
                       "--out", str(out)])  # fmt: skip
    if status != 0 and not (out / "run.mp4").exists():
        pytest.skip("no offscreen OpenGL here")
    assert status == 0 and len(decode(out / "run.mp4")) == 31  # 1 s at 30 fps


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"out": "x.avi"}, "must end in .mp4 or .gif"),
    ({"fps": 0.0}, "fps must be in"),
    ({"speed": float("nan")}, "speed must be in"),
    ({"width": 10}, "width must be an integer"),
    ({"camera": "drone"}, "camera must be one of chase, top, side"),
])  # fmt: skip
def test_bad_requests_are_one_clear_error(run_dir, tmp_path, kwargs, message):
    from usv_mujoco.plots.video import render_video

    if "out" in kwargs:
        kwargs = {**kwargs, "out": tmp_path / kwargs["out"]}
    with pytest.raises(UsvError, match=message):
        render_video(run_dir, **kwargs)
    assert not list(tmp_path.iterdir())


def test_a_folder_without_a_run_is_named(tmp_path):
    from usv_mujoco.plots.video import render_video

    with pytest.raises(UsvError, match="is not a run's folder: it needs the log.csv and scenario.toml"):
        render_video(tmp_path)


def test_without_opengl_the_error_says_how_to_get_it(run_dir, tmp_path, monkeypatch):
    import mujoco

    from usv_mujoco.plots.video import render_video

    def no_gl(*args, **kwargs):
        raise RuntimeError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", no_gl)
    with pytest.raises(UsvError, match="set MUJOCO_GL=egl"):
        render_video(run_dir, tmp_path / "x.mp4")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_the_commands_that_draw_get_an_opengl_backend():
    from usv_mujoco.__main__ import renders

    assert renders(["render", "out"]) and renders(["run", "--speed", "1", "--video"])
    assert not renders(["run", "--speed", "1"]) and not renders(["--help"]) and not renders(["view"])
