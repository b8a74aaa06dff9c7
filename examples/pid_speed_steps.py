"""The seed's experiment from Python: PID surge-speed control through speed steps 0.5 → 1 → 2 m/s.

    python examples/pid_speed_steps.py [--duration 60]

Shows: loading the shipped ``speed-steps`` scenario, changing it with
``dataclasses.replace``, and reading the tracking figures of the summary.
"""

from __future__ import annotations

import argparse
import dataclasses

import usv_mujoco as usv


def main(duration: float = 60.0) -> list[dict]:
    """Run the speed steps; returns the per-step tracking figures."""
    scenario = dataclasses.replace(usv.builtin_scenario("speed-steps"), duration=duration)
    result = usv.run(scenario)
    steps = result.summary.get("speed_tracking", [])
    for s in steps:
        settle = "not settled" if s["settling_time"] is None else f"settles in {s['settling_time']:.2f} s"
        print(f"step to {s['setpoint']:.1f} m/s at t = {s['t_step']:.0f} s: {settle}, "
              f"overshoot {s['overshoot_percent']:.2f} %")  # fmt: skip
    return steps


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=60.0, help="simulated time [s] (default 60)")
    main(**vars(p.parse_args()))
