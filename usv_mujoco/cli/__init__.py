"""The command line: one module per command, the shared options, signals and exit statuses."""

from usv_mujoco._moved import package_getattr

# the flat layout's usv_mujoco.cli module was replaced by this package: its names resolve, deprecated
__getattr__ = package_getattr(__name__)
