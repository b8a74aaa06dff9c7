"""Speed benchmark: the same code as ``usv-mujoco bench`` (see usv_mujoco/bench/measure.py).

python benchmarks/bench.py [--repeat 7] [--json]
"""

import sys

from usv_mujoco.__main__ import command_line

if __name__ == "__main__":
    sys.exit(command_line(["bench", *sys.argv[1:]]))
