"""Sweeps: a spec of many runs, run on Dask, stored in SQLite, reported as tables and plots."""

from usv_mujoco._moved import package_getattr

# the flat layout's usv_mujoco.sweep module was replaced by this package: its names resolve, deprecated
__getattr__ = package_getattr(__name__)
