#!/usr/bin/env python3
"""Whole-process timings of the commands people run: now :mod:`usv_mujoco.bench.processes`
(``usv-mujoco bench --processes``); kept so that the README's older command still works."""

import sys

from usv_mujoco.bench.processes import main

if __name__ == "__main__":
    sys.exit(main())
