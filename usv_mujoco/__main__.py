"""``python -m usv_mujoco`` = the ``usv-mujoco`` command."""

import sys

from usv_mujoco.cli.entry import main

sys.exit(main())
