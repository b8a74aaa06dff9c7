"""Sensors: IMU, GPS and odometry models, their gz-sensors noise, sensors.csv, geodesy."""

from usv_mujoco._moved import package_getattr

# the flat layout's usv_mujoco.sensors module was replaced by this package: its names resolve, deprecated
__getattr__ = package_getattr(__name__)
