"""Benchmarks behind ``usv-mujoco bench``: full physics against bare mj_step, fleets, rollout."""

from usv_mujoco._moved import package_getattr

# the flat layout's usv_mujoco.bench module was replaced by this package: its names resolve, deprecated
__getattr__ = package_getattr(__name__)
