"""``usv-mujoco render``: a run's log replayed into a video (usv_mujoco/plots/video.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

from usv_mujoco.io.numbers import decimal_float, decimal_int

EPILOG = """\
examples:
  usv-mujoco run --waypoints "30,0;30,30;0,30;0,0" --duration 150 --out sq
  usv-mujoco render sq                                  # sq/run.mp4, 30 fps, chase camera
  usv-mujoco render sq --camera top --speed 4 --out sq/top.mp4
  usv-mujoco render sq --fps 10 --width 320 --height 240 --out sq/run.gif
  usv-mujoco run --speed 1.5 --video --out demo         # the same, straight after the run

what it shows: the hull at the logged pose (interpolated at each frame's
time), followed by the camera (chase: behind and above along its heading;
top: straight above, north up; side: off its starboard beam), on the calm
water plane (in waves the hull is seen rising and falling through it), with
the track so far drawn on the water in yellow. Frame k is t = k * speed / fps
seconds into the run. MP4 is H.264 through imageio-ffmpeg (its own ffmpeg);
GIF through Pillow (at most 1500 frames).

headless: MuJoCo's offscreen renderer needs OpenGL; without a display the
command uses Mesa's EGL (MUJOCO_GL=egl; osmesa works too). On Debian:
apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri (.ci/run does).
"""


def register(sub: argparse._SubParsersAction) -> None:
    from usv_mujoco.plots.cameras import CAMERAS

    p = sub.add_parser(
        "render",
        help="replay a run's log into a video (MP4 or GIF) through MuJoCo's offscreen renderer",
        description="Replay the log of a run folder (log.csv, scenario.toml) into a video.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )
    p.add_argument("run_dir", metavar="OUT_DIR", help="a run's output folder (usv-mujoco run --out)")
    p.add_argument("--out", default=None, metavar="FILE", help="the video, .mp4 or .gif (default OUT_DIR/run.mp4)")
    p.add_argument("--fps", type=decimal_float, default=30.0, help="frames per second, 1 to 120 (default 30)")
    p.add_argument("--camera", choices=list(CAMERAS), default="chase", help="camera (default chase)")
    p.add_argument("--speed", type=decimal_float, default=1.0,
                   help="simulated seconds per video second, over 0 and at most 100 (default 1)")  # fmt: skip
    p.add_argument("--width", type=decimal_int, default=640, help="frame width [px] (default 640)")
    p.add_argument("--height", type=decimal_int, default=480, help="frame height [px] (default 480)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_render)


def cmd_render(args) -> int:
    from usv_mujoco.plots.video import write_video

    path = write_video(Path(args.run_dir), args.out, fps=args.fps, camera=args.camera, speed=args.speed,
                       width=args.width, height=args.height, progress=not args.no_progress)  # fmt: skip
    print(f"wrote {path}")
    return 0
