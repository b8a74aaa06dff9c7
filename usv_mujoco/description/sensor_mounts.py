"""Read the sensors a description declares: rate, pose on base_link, every noise parameter.

One reader for both VRX lines and our own description (an expanded URDF):

* Gazebo Sim / SDF sensors inside ``<gazebo reference="LINK">``:
  ``<sensor type="imu">`` (``<imu><angular_velocity>|<linear_acceleration>
  <x>|<y>|<z><noise type="gaussian">``) and ``<sensor type="navsat">`` (or
  ``gps``; ``<navsat><position_sensing><horizontal>|<vertical><noise>``),
  each with ``<update_rate>`` [Hz] and an optional ``<pose>`` (x y z roll
  pitch yaw, on its link); the gz ``OdometryPublisher`` plugin
  (``<odom_publish_frequency>``, ``<robot_base_frame>``) as odometry.
* VRX 1 (Gazebo classic) plugins: ``hector_gazebo_ros_imu``
  (``<updateRate>``, ``<bodyName>``, ``<accelGaussianNoise>``,
  ``<rateGaussianNoise>``), ``hector_gazebo_ros_gps`` (``<gaussianNoise>``
  on the ENU position) and ``gazebo_ros_p3d`` (odometry). Their offsets and
  drifts are a different model from gz-sensors'; VRX 1 sets them all to 0,
  and a non-zero one is refused with a message rather than approximated.
* A lidar: ``<sensor type="gpu_ray">`` (or ``gpu_lidar``, ``ray``, ``lidar``) with ``<ray><scan>``
  ``<horizontal>|<vertical>`` (samples × resolution, min/max angle [rad]), ``<range>`` (min, max [m]) and a
  ``<noise>`` block on the range.
* A camera: ``<sensor type="camera">`` with ``<camera>`` ``<horizontal_fov>`` [rad], ``<image>``
  ``<width>``, ``<height>`` [px], ``<clip>`` ``<near>``, ``<far>`` [m] and a ``<noise>`` block (on pixel
  intensities in [0, 1]), its mount the sensor's pose on its link (gz: looking along its x axis).
* The acoustic pinger receiver: VRX 2's ``AcousticPingerPlugin``
  (``<range_noise>``, ``<bearing_noise>``, ``<elevation_noise>``, each a
  ``<noise>`` block; ``<position>``: where its pinger starts, world ENU) and
  VRX 1's ``usv_gazebo_acoustic_pinger_plugin`` (``<rangeNoise>``, ...). Both
  measure from the vessel's model pose: the receiver sits at base_link's
  origin. Neither description sets a rate: the plugins' default, 1 Hz
  (``<update_rate>`` / ``<updateRate>`` when given). Bearing and elevation must
  carry the same noise block (one block for the two angles).

A noise block keeps the fields of :data:`usv_mujoco.description.params.NOISE_FIELDS`
(missing tags: 0, gz-sensors' defaults); x, y and z of a channel must carry
the same block (one noise model per channel, each axis drawn independently).
A sensor without an update rate (gz: 0 means every step) is left out with a
warning. The first sensor of a kind is named after the kind (``imu``,
``gps``, ``odometry``, ``pinger``), later ones ``imu_2`` ...
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable

import numpy as np

from usv_mujoco.description.gazebo_names import numbers_of, plugin_key, xml_number
from usv_mujoco.description.params import NOISE_FIELDS, SensorMount
from usv_mujoco.errors import DescriptionError, UsvWarning
from usv_mujoco.physics.frames import euler_zyx_to_quat, mat_to_quat, quat_to_euler_zyx, quat_to_mat

__all__ = ["LinkPose", "parse_sensors"]

#: link name → its 4×4 pose in base_link (body FLU) [m]; raises DescriptionError for an unknown link
LinkPose = Callable[[str], np.ndarray]

_GZ_ODOMETRY = "gz-sim-odometry-publisher-system"
_HECTOR_IMU = "hector_gazebo_ros_imu"
_HECTOR_GPS = "hector_gazebo_ros_gps"
_P3D = "gazebo_ros_p3d"
_PINGERS = {
    "AcousticPingerPlugin": ("range_noise", "bearing_noise", "elevation_noise", "update_rate"),
    "usv_gazebo_acoustic_pinger_plugin": ("rangeNoise", "bearingNoise", "elevationNoise", "updateRate"),
}
#: the pinger plugins' update rate when the description gives none [Hz]
PINGER_DEFAULT_RATE = 1.0


def _numbers(el: ET.Element | None, tag: str, n: int, where: str) -> tuple[float, ...] | None:
    child = el.find(tag) if el is not None else None
    if child is None or not (child.text or "").strip():
        return None
    return numbers_of(child.text or "", n, f"{where}: <{tag}>", repeat_one=True)


def _noise(el: ET.Element | None, where: str) -> dict[str, float]:
    """The fields of one ``<noise>`` element ({} for none or ``type="none"``)."""
    if el is None:
        return {}
    kind = (el.get("type") or el.findtext("type") or "").strip().lower()  # an attribute (SDF) or a child
    if kind in ("", "none"):
        return {}
    if kind not in ("gaussian", "gaussian_quantized"):
        raise DescriptionError(f"{where}: noise type {kind!r} is not supported (gaussian, gaussian_quantized, none)")
    values = {f: xml_number(el, f, 0.0, where) for f in NOISE_FIELDS}
    return {f: v for f, v in values.items() if v}


def _axes_noise(channel: ET.Element | None, where: str) -> dict[str, float]:
    """The one noise block of a channel's x, y, z (refused when they differ)."""
    if channel is None:
        return {}
    blocks = [_noise(channel.find(f"{a}/noise"), f"{where} <{a}>") for a in "xyz"]
    if any(b != blocks[0] for b in blocks[1:]):
        raise DescriptionError(f"{where}: the x, y and z noise blocks differ; usv-mujoco models one block per channel")
    return blocks[0]


def _pose_matrix(xyz, rpy) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = quat_to_mat(euler_zyx_to_quat(*rpy))
    m[:3, 3] = xyz
    return m


def _mount(link_pose: LinkPose, link: str, local: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    pose = link_pose(link) @ local
    rpy = quat_to_euler_zyx(mat_to_quat(pose[:3, :3]))
    return tuple(float(c) for c in pose[:3, 3]), tuple(float(c) for c in rpy)


def _rate(value: float | None, what: str) -> float | None:
    if value is None or value <= 0:
        warnings.warn(f"{what}: no update rate (> 0 Hz) given; the sensor is left out", UsvWarning, stacklevel=4)
        return None
    return value


def parse_sensors(root: ET.Element, link_pose: LinkPose, base_link: str) -> tuple[SensorMount, ...]:
    """The sensors of an expanded URDF's ``root`` (module docstring), in document order."""
    found: list[tuple[str, dict]] = []
    for gz in root.iter("gazebo"):
        link = gz.get("reference") or base_link
        for sensor in gz.findall("sensor"):
            found += _sdf_sensor(sensor, link, link_pose)
        for plugin in gz.findall("plugin"):
            found += _plugin_sensor(plugin, base_link, link_pose)
    counts: dict[str, int] = {}
    out = []
    for kind, fields in found:
        counts[kind] = counts.get(kind, 0) + 1
        name = kind if counts[kind] == 1 else f"{kind}_{counts[kind]}"
        out.append(SensorMount(name=name, kind=kind, **fields))
    return tuple(out)


_LIDARS = ("gpu_ray", "gpu_lidar", "ray", "lidar")


def _lidar(ray: ET.Element | None, where: str) -> dict[str, float]:
    """A lidar's fan from its ``<ray>`` (or ``<lidar>``) block: samples (samples x resolution), angles, range."""
    scan: dict[str, float] = {}
    for axis, key in (("horizontal", "samples"), ("vertical", "beams")):
        el = ray.find(f"scan/{axis}") if ray is not None else None
        if el is None:
            if axis == "horizontal":
                raise DescriptionError(f"{where}: no <scan><horizontal> block")
            scan.update(beams=1.0, min_vertical=0.0, max_vertical=0.0)
            continue
        count = xml_number(el, "samples", 1.0, where) * xml_number(el, "resolution", 1.0, where)
        if count < 1 or count != int(count):
            raise DescriptionError(f"{where}: <{axis}> samples x resolution must be a whole number >= 1, got {count}")
        scan[key] = float(count)
        short = "horizontal" if axis == "horizontal" else "vertical"
        scan[f"min_{short}"] = xml_number(el, "min_angle", 0.0, where)
        scan[f"max_{short}"] = xml_number(el, "max_angle", 0.0, where)
    span = ray.find("range") if ray is not None else None
    scan["min_range"] = xml_number(span, "min", 0.0, where)
    scan["max_range"] = xml_number(span, "max", 130.0, where)
    return scan


def _camera(sensor: ET.Element, where: str) -> dict:
    """A camera's image and pixel noise from its ``<camera>`` block (gz-sensors' defaults where a tag is missing:
    320 x 240, 1.047 rad, clip 0.1-100 m)."""
    camera = sensor.find("camera")
    image = camera.find("image") if camera is not None else None
    clip = camera.find("clip") if camera is not None else None
    out = {"width": xml_number(image, "width", 320.0, where), "height": xml_number(image, "height", 240.0, where),
           "horizontal_fov": xml_number(camera, "horizontal_fov", 1.047, where),
           "near": xml_number(clip, "near", 0.1, where), "far": xml_number(clip, "far", 100.0, where)}  # fmt: skip
    for k in ("width", "height"):
        if out[k] != int(out[k]) or out[k] < 1:
            raise DescriptionError(f"{where}: the image {k} must be a whole number of pixels >= 1, got {out[k]}")
    noise = _noise(camera.find("noise") if camera is not None else None, f"{where} <noise>")
    return {"image": out, "noise": {"pixel": noise}}


def _sdf_sensor(sensor: ET.Element, link: str, link_pose: LinkPose) -> list[tuple[str, dict]]:
    kind = (sensor.get("type") or "").strip().lower()
    if kind not in ("imu", "navsat", "gps", "camera", *_LIDARS):
        return []  # depth cameras, contact sensors...: not simulated
    where = f"sensor {sensor.get('name') or kind} on {link}"
    rate = _rate(xml_number(sensor, "update_rate", None, where), where)
    if rate is None:
        return []
    pose = _numbers(sensor, "pose", 6, where) or (0.0,) * 6
    position, rpy = _mount(link_pose, link, _pose_matrix(pose[:3], pose[3:]))
    if kind == "camera":
        return [("camera", dict(rate=rate, position=position, rpy=rpy, link=link, **_camera(sensor, where)))]
    if kind in _LIDARS:
        ray = sensor.find("ray") if sensor.find("ray") is not None else sensor.find("lidar")
        noise = {"range": _noise(ray.find("noise") if ray is not None else None, f"{where} <noise>")}
        return [("lidar", dict(rate=rate, position=position, rpy=rpy, noise=noise, link=link,
                               scan=_lidar(ray, where)))]  # fmt: skip
    if kind == "imu":
        imu = sensor.find("imu")
        noise = {"angular_velocity": _axes_noise(imu.find("angular_velocity") if imu is not None else None,
                                                 f"{where} <angular_velocity>"),
                 "linear_acceleration": _axes_noise(imu.find("linear_acceleration") if imu is not None else None,
                                                    f"{where} <linear_acceleration>")}  # fmt: skip
        return [("imu", dict(rate=rate, position=position, rpy=rpy, noise=noise, link=link))]
    sensing = sensor.find(f"{kind}/position_sensing")
    noise = {axis: _noise(sensing.find(f"{axis}/noise") if sensing is not None else None, f"{where} <{axis}>")
             for axis in ("horizontal", "vertical")}  # fmt: skip
    return [("gps", dict(rate=rate, position=position, rpy=rpy, noise=noise, link=link))]


def _zero(plugin: ET.Element, tags: tuple[str, ...], where: str) -> None:
    for tag in tags:
        values = _numbers(plugin, tag, 3, where)
        if values is not None and any(values):
            raise DescriptionError(f"{where}: <{tag}> is not modelled (hector's offsets and drifts are not gz-sensors' "
                                   "noise model; VRX 1 sets them to 0)")  # fmt: skip


def _hector_noise(plugin: ET.Element, tag: str, where: str) -> dict[str, float]:
    values = _numbers(plugin, tag, 3, where)
    if values is None or not any(values):
        return {}
    if len(set(values)) != 1:
        raise DescriptionError(f"{where}: <{tag}> differs between axes; usv-mujoco models one block per channel")
    return {"stddev": abs(values[0])}


def _pinger(plugin: ET.Element, tags: tuple[str, str, str, str], base_link: str, link_pose: LinkPose,
            where: str) -> list[tuple[str, dict]]:  # fmt: skip
    """The pinger receiver of a VRX pinger plugin (module docstring)."""
    range_tag, bearing_tag, elevation_tag, rate_tag = tags
    rate = _rate(xml_number(plugin, rate_tag, PINGER_DEFAULT_RATE, where), where)
    if rate is None:
        return []
    bearing = _noise(plugin.find(f"{bearing_tag}/noise"), f"{where} <{bearing_tag}>")
    elevation = _noise(plugin.find(f"{elevation_tag}/noise"), f"{where} <{elevation_tag}>")
    if bearing != elevation:
        raise DescriptionError(f"{where}: the bearing and elevation noise blocks differ; usv-mujoco models one "
                               "block for the two angles")  # fmt: skip
    noise = {"range": _noise(plugin.find(f"{range_tag}/noise"), f"{where} <{range_tag}>"), "angles": bearing}
    target = _numbers(plugin, "position", 3, where) or ()
    position, rpy = _mount(link_pose, base_link, np.eye(4))
    return [("pinger", dict(rate=rate, position=position, rpy=rpy, noise=noise, link=base_link, target=target))]


def _plugin_sensor(plugin: ET.Element, base_link: str, link_pose: LinkPose) -> list[tuple[str, dict]]:
    key = plugin_key(plugin.get("filename", ""))
    where = f"plugin {plugin.get('filename')}"
    if key in _PINGERS:
        return _pinger(plugin, _PINGERS[key], base_link, link_pose, where)
    if key == _GZ_ODOMETRY:
        link = (plugin.findtext("robot_base_frame") or base_link).strip()
        rate = _rate(xml_number(plugin, "odom_publish_frequency", None, where), where)
        if rate is None:
            return []
        position, rpy = _mount(link_pose, link, np.eye(4))
        return [("odometry", dict(rate=rate, position=position, rpy=rpy, link=link))]
    if key not in (_HECTOR_IMU, _HECTOR_GPS, _P3D):
        return []
    link = (plugin.findtext("bodyName") or base_link).strip()
    rate = _rate(xml_number(plugin, "updateRate", None, where), where)
    if rate is None:
        return []
    position, rpy = _mount(link_pose, link, np.eye(4))
    if key == _HECTOR_IMU:
        _zero(plugin, ("accelOffset", "accelDrift", "rateOffset", "rateDrift", "yawOffset", "yawDrift"), where)
        noise = {"angular_velocity": _hector_noise(plugin, "rateGaussianNoise", where),
                 "linear_acceleration": _hector_noise(plugin, "accelGaussianNoise", where)}  # fmt: skip
        return [("imu", dict(rate=rate, position=position, rpy=rpy, noise=noise, link=link))]
    if key == _HECTOR_GPS:
        _zero(plugin, ("offset", "drift"), where)
        sigma = _numbers(plugin, "gaussianNoise", 3, where)
        noise = {}
        if sigma is not None and any(sigma):
            noise = {"horizontal": {"stddev": abs(sigma[0])}, "vertical": {"stddev": abs(sigma[2])}}
            if sigma[0] != sigma[1]:
                raise DescriptionError(f"{where}: <gaussianNoise> differs between the horizontal axes")
        return [("gps", dict(rate=rate, position=position, rpy=rpy, noise=noise, link=link))]
    return [("odometry", dict(rate=rate, position=position, rpy=rpy, link=link))]
