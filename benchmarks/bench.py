"""Speed benchmark: the same code as ``usv-mujoco bench`` (see usv_mujoco/bench/measure.py).

python benchmarks/bench.py [--repeat 7] [--json]
"""

import sys

from usv_mujoco.cli.commands import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
