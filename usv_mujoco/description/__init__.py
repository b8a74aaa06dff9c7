"""Vessel descriptions: xacro/URDF to MJCF, the Gazebo parameter and sensor readers, loading a model."""

from usv_mujoco._moved import package_getattr

# the flat layout's usv_mujoco.description module was replaced by this package: its names resolve, deprecated
__getattr__ = package_getattr(__name__)
