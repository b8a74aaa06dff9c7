"""Your own controller in a scripted loop: a proportional surge-speed and heading law, step by step.

    python examples/own_controller.py [--duration 30] [--speed 1.5] [--heading 45]

Shows: ``usv_mujoco.Simulation`` stepped by hand, ``planar_state()`` as the
controller's input (x, y [m], yaw [rad], u, v [m/s], r [rad/s]) and
``step(commands)`` by thruster name (the WAM-V's commands are in [-1, 1]).
"""

from __future__ import annotations

import argparse
import math

import usv_mujoco as usv
from usv_mujoco.physics.frames import wrap_angle


def my_controller(speed: float, heading: float, yaw: float, u: float) -> dict[str, float]:
    """Thrust from the speed error, differential thrust from the heading error (radians)."""
    base = 0.35 * speed + 0.8 * (speed - u)
    turn = 0.6 * wrap_angle(heading - yaw)
    return {"left": base - turn, "right": base + turn}


def main(duration: float = 30.0, speed: float = 1.5, heading: float = 45.0) -> tuple[float, float]:
    """Run the loop; returns the final (surge speed [m/s], heading [deg])."""
    sim = usv.Simulation("wamv")
    control_every = round(0.05 / sim.dt)  # the controller runs at 20 Hz, the physics at 250 Hz
    for k in range(round(duration / sim.dt)):
        if k % control_every == 0:
            _t, _x, _y, yaw, u, _v, _r = sim.planar_state()
            commands = my_controller(speed, math.radians(heading), yaw, u)
            commands = {name: max(-1.0, min(1.0, c)) for name, c in commands.items()}
            sim.step(commands)
        else:
            sim.step()
    _t, _x, _y, yaw, u, _v, _r = sim.planar_state()
    print(f"after {duration:.0f} s: u = {u:.2f} m/s (asked {speed}), heading {math.degrees(yaw):.1f} deg "
          f"(asked {heading})")  # fmt: skip
    return u, math.degrees(yaw)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=30.0, help="simulated time [s] (default 30)")
    p.add_argument("--speed", type=float, default=1.5, help="surge speed setpoint [m/s] (default 1.5)")
    p.add_argument("--heading", type=float, default=45.0, help="heading setpoint [deg ENU] (default 45)")
    main(**vars(p.parse_args()))
