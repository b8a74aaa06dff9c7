"""``python -m usv_mujoco`` = the ``usv-mujoco`` command."""

import sys

from usv_mujoco.entry import main

sys.exit(main())
