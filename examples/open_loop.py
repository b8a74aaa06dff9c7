"""Open loop: both engines at 60 %, then a turn; print the speed and the track.

    python examples/open_loop.py [--duration 40]

Shows: building a Scenario in Python, ``usv_mujoco.run`` and the Result's
columns (NumPy arrays, SI units, angles in radians in the log).
"""

from __future__ import annotations

import argparse
import math

import usv_mujoco as usv


def main(duration: float = 40.0) -> float:
    """Run the scenario; returns the final surge speed [m/s]."""
    scenario = usv.Scenario(
        name="open-loop",
        duration=duration,
        environment=usv.Environment(wind=usv.Wind(speed=4.0, direction=math.radians(90.0))),  # towards north
        drive=usv.Drive(commands=(("left", 0.6), ("right", 0.8))),  # more starboard thrust: turns to port
    )
    result = usv.run(scenario)
    t, x, y, yaw, u = (result[c] for c in ("t", "x", "y", "yaw", "u"))
    for k in range(0, len(t), max(1, len(t) // 8)):
        print(f"t = {t[k]:5.1f} s   x = {x[k]:6.1f} m   y = {y[k]:6.1f} m   "
              f"heading = {math.degrees(yaw[k]):6.1f} deg   u = {u[k]:.2f} m/s")  # fmt: skip
    print(f"final surge speed {u[-1]:.2f} m/s after {t[-1]:.0f} s ({result.summary['realtime_factor']:.0f}x real time)")
    return float(u[-1])


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=40.0, help="simulated time [s] (default 40)")
    main(**vars(p.parse_args()))
