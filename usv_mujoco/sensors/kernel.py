"""The sensor laws, compiled: the one definition of every IMU, GPS, odometry and pinger sample and of its noise.

:class:`usv_mujoco.sensors.models.SensorSuite` keeps its sensors in one :data:`SENSOR` table (one record per
sensor: its kind, period, next and last sample times, mount, lever arm, noise blocks and their biases). After
every physics step :func:`poll_sensors` reads the vessel's state for each sensor whose sample is due and
writes one row of :data:`ROW_WIDTH` values per sample: the time, the sensor's index, then its values in the
order of :data:`IMU_VALUES`, :data:`GPS_VALUES`, :data:`ODOMETRY_VALUES` or :data:`PINGER_VALUES`. The same
function runs after a Python step (``SensorSuite.poll``) and inside the kernel's compiled loop (an observer,
:mod:`usv_mujoco.physics.callbacks`): the same samples either way.

Noise is gz-sensors' Gaussian model (:func:`usv_mujoco.sensors.noise.apply_noise`); its N(0, 1)
deviates are read in order from a buffer the suite fills from its seeded generator (the same sequence as
one draw per use). Rotations are the package's own (:mod:`usv_mujoco.physics.frames`), sums left to right,
so a sample does not depend on the BLAS library or the CPU. A GPS row holds the antenna's noisy ENU position
[m]: its WGS-84 latitude and longitude are computed from it (:func:`usv_mujoco.sensors.geodesy.to_geodetic`)
when the sample is read.

The acoustic pinger receiver (VRX's ``AcousticPingerPlugin``) measures where its pinger, at the world point
``target`` of its record, lies from the vessel: with d = R_mountᵀ Rᵀ (p_pinger − p_receiver) (R the base_link
→ world rotation, p_receiver its mount point; VRX's sits at the origin), range = |d|, bearing =
atan2(d_y, d_x) (counter-clockwise from the bow), elevation = atan2(d_z, √(d_x² + d_y²)); Gaussian noise on
the range (one group) and on bearing and elevation (the other).

Units SI; world ENU z-up; body FLU; quaternions [w, x, y, z].
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.physics.callbacks import bytes_at, float64_array, int64_array, observer
from usv_mujoco.physics.frames import cross, euler_from_quat, rotate, rotate_inverse, rotation_from_quat
from usv_mujoco.physics.jit import compiled
from usv_mujoco.sensors.noise import N_SIGMA_B, N_STDDEV, N_TAU, NOISE_WIDTH, apply_noise
from usv_mujoco.sim_time import TIME_SLACK

__all__ = [
    "GPS_VALUES",
    "IMU_VALUES",
    "KIND_GPS",
    "KIND_IMU",
    "KIND_ODOMETRY",
    "KIND_PINGER",
    "ODOMETRY_VALUES",
    "PINGER_VALUES",
    "ROW_WIDTH",
    "SENSOR",
    "draws_per_sample",
    "poll_sensors",
    "sensors_observer",
    "specific_force_at",
]

KIND_IMU, KIND_GPS, KIND_ODOMETRY, KIND_PINGER = 0, 1, 2, 3
#: an IMU row's values: measured gyro [rad/s] and specific force [m/s²] (sensor frame), the sensor frame's
#: orientation in world ENU, the same two without noise
IMU_VALUES = ("gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z", "qw", "qx", "qy", "qz",
              "true_gyro_x", "true_gyro_y", "true_gyro_z", "true_accel_x", "true_accel_y", "true_accel_z")  # fmt: skip
#: a GPS row's values: the antenna's measured ENU position (noise included) and its true one [m]
GPS_VALUES = ("east", "north", "up", "true_x", "true_y", "true_z")
#: an odometry row's values: base_link's true pose (world ENU, ZYX) and body velocities
ODOMETRY_VALUES = ("x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")
#: a pinger row's values: measured range [m], bearing and elevation [rad] (receiver frame), the same without
#: noise, and the pinger's world ENU position [m] it measured
PINGER_VALUES = ("range", "bearing", "elevation", "true_range", "true_bearing", "true_elevation",
                 "pinger_x", "pinger_y", "pinger_z")  # fmt: skip
#: values in a row: time [s], sensor index, then at most 16 values
ROW_WIDTH = 2 + len(IMU_VALUES)

#: one sensor's record; ``noise[g]`` / ``bias[g]`` are its noise groups (IMU: gyro, accel; GPS: horizontal
#: with two channels, vertical with one; pinger: range with one, bearing and elevation with two),
#: ``channels[g]`` how many channels each has (0: no group); ``target``: a pinger's world position [m]
SENSOR = np.dtype(
    [
        ("kind", "i8"),
        ("period", "f8"),  # [s]: 1 / rate
        ("next_time", "f8"),  # [s]: the next sample's nominal time
        ("last_time", "f8"),  # [s]: the last sample's time
        ("lever", "f8", (3,)),  # mount point on base_link [m], body FLU
        ("mount", "f8", (9,)),  # sensor → body rotation, row-major
        ("gravity", "f8"),  # |g| [m/s²]
        ("channels", "i8", (2,)),
        ("noise", "f8", (2, NOISE_WIDTH)),
        ("bias", "f8", (2, 3)),
        ("target", "f8", (3,)),
    ],
    align=True,
)


def draws_per_sample(sensor) -> int:
    """The N(0, 1) deviates one sample of this :data:`SENSOR` record draws (its noise's white and drift parts)."""
    total = 0
    for g in range(2):
        noise = sensor["noise"][g]
        dynamic = noise[N_SIGMA_B] > 0 and noise[N_TAU] > 0
        total += int(sensor["channels"][g]) * (int(dynamic) + int(noise[N_STDDEV] > 0))
    return total


@compiled
def quat_from_rotation(r):
    """Unit quaternion (w, x, y, z), w >= 0, of the row-major rotation 9-tuple ``r`` (Shepperd's branches)."""
    tr = r[0] + r[4] + r[8]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = 0.25 * s, (r[7] - r[5]) / s, (r[2] - r[6]) / s, (r[3] - r[1]) / s
    elif r[0] > r[4] and r[0] > r[8]:
        s = math.sqrt(1.0 + r[0] - r[4] - r[8]) * 2
        w, x, y, z = (r[7] - r[5]) / s, 0.25 * s, (r[1] + r[3]) / s, (r[2] + r[6]) / s
    elif r[4] > r[8]:
        s = math.sqrt(1.0 + r[4] - r[0] - r[8]) * 2
        w, x, y, z = (r[2] - r[6]) / s, (r[1] + r[3]) / s, 0.25 * s, (r[5] + r[7]) / s
    else:
        s = math.sqrt(1.0 + r[8] - r[0] - r[4]) * 2
        w, x, y, z = (r[3] - r[1]) / s, (r[2] + r[6]) / s, (r[5] + r[7]) / s, 0.25 * s
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    if w < 0:
        return -w, -x, -y, -z
    return w, x, y, z


@compiled
def compose(a, b):
    """The rotation a b of two row-major 9-tuples (sums left to right)."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6], a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )  # fmt: skip


@compiled
def specific_force_at(rot, a0, a1, a2, alpha0, alpha1, alpha2, w0, w1, w2, l0, l1, l2, gravity):
    """Specific force [m/s²] in body axes at the point (l0, l1, l2) [m] of a rigid body: a_p − g with
    a_p = Rᵀ a_o + α × l + ω × (ω × l); ``rot`` the body → world 9-tuple, (a0, a1, a2) the world acceleration of
    the body origin [m/s²], α and ω the body's angular acceleration [rad/s²] and velocity [rad/s] in body axes,
    ``gravity`` |g| [m/s²] along world −z. At rest it reads +g up."""
    a_o = rotate_inverse(rot, a0, a1, a2)
    tangential = cross(alpha0, alpha1, alpha2, l0, l1, l2)
    wl = cross(w0, w1, w2, l0, l1, l2)
    centripetal = cross(w0, w1, w2, wl[0], wl[1], wl[2])
    g = rotate_inverse(rot, 0.0, 0.0, -gravity)
    return (a_o[0] + tangential[0] + centripetal[0] - g[0], a_o[1] + tangential[1] + centripetal[1] - g[1],
            a_o[2] + tangential[2] + centripetal[2] - g[2])  # fmt: skip


@compiled
def range_bearing_elevation(rot, mount, ex, ey, ez):
    """(range [m], bearing, elevation [rad]) of the world vector (ex, ey, ez) [m] from a receiver to its pinger,
    in the receiver's frame (``rot`` body → world, ``mount`` receiver → body, 9-tuples): d = mountᵀ rotᵀ e,
    range |d|, bearing atan2(d_y, d_x) (counter-clockwise from the receiver's x axis: the bow), elevation
    atan2(d_z, √(d_x² + d_y²)) (up positive)."""
    body = rotate_inverse(rot, ex, ey, ez)
    dx, dy, dz = rotate_inverse(mount, body[0], body[1], body[2])
    return (math.sqrt(dx * dx + dy * dy + dz * dz), math.atan2(dy, dx),
            math.atan2(dz, math.sqrt(dx * dx + dy * dy)))  # fmt: skip


@compiled
def read_sensor(s, t, dt, qpos, qvel, qacc, qa, va, normals, cursor, row):
    """One sample of sensor record ``s`` from the state after a step into ``row`` (module docstring); ``dt``
    [s] since its previous sample. Returns the cursor into ``normals`` after the deviates it used.

    IMU: the specific force at the mount point (:func:`specific_force_at`, from MuJoCo's free-joint ``qacc``:
    world linear acceleration of the origin, body angular acceleration), turned into the sensor frame by the
    mount.
    """
    rot = rotation_from_quat(qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6])
    m = (s.mount[0], s.mount[1], s.mount[2], s.mount[3], s.mount[4], s.mount[5], s.mount[6], s.mount[7], s.mount[8])
    lx, ly, lz = s.lever[0], s.lever[1], s.lever[2]
    v = row[2:]
    if s.kind == KIND_IMU:
        wx, wy, wz = qvel[va + 3], qvel[va + 4], qvel[va + 5]
        ax, ay, az = qacc[va + 3], qacc[va + 4], qacc[va + 5]
        gyro = rotate_inverse(m, wx, wy, wz)
        force = specific_force_at(rot, qacc[va], qacc[va + 1], qacc[va + 2], ax, ay, az, wx, wy, wz, lx, ly, lz,
                                  s.gravity)  # fmt: skip
        accel = rotate_inverse(m, force[0], force[1], force[2])
        for i in range(3):
            v[i] = gyro[i]
            v[3 + i] = accel[i]
            v[10 + i] = gyro[i]
            v[13 + i] = accel[i]
        cursor = apply_noise(s.noise[0], s.bias[0], s.channels[0], v, 0, dt, normals, cursor)
        cursor = apply_noise(s.noise[1], s.bias[1], s.channels[1], v, 3, dt, normals, cursor)
        q = quat_from_rotation(compose(rot, m))
        for i in range(4):
            v[6 + i] = q[i]
    elif s.kind == KIND_GPS:
        arm = rotate(rot, lx, ly, lz)
        for i in range(3):
            v[i] = qpos[qa + i] + arm[i]
            v[3 + i] = v[i]
        cursor = apply_noise(s.noise[0], s.bias[0], s.channels[0], v, 0, dt, normals, cursor)
        cursor = apply_noise(s.noise[1], s.bias[1], s.channels[1], v, 2, dt, normals, cursor)
    elif s.kind == KIND_PINGER:
        arm = rotate(rot, lx, ly, lz)
        ex = s.target[0] - qpos[qa] - arm[0]  # receiver → pinger, world ENU [m]
        ey = s.target[1] - qpos[qa + 1] - arm[1]
        ez = s.target[2] - qpos[qa + 2] - arm[2]
        measured = range_bearing_elevation(rot, m, ex, ey, ez)
        for i in range(3):
            v[i] = v[3 + i] = measured[i]
        for i in range(3):
            v[6 + i] = s.target[i]
        cursor = apply_noise(s.noise[0], s.bias[0], s.channels[0], v, 0, dt, normals, cursor)
        cursor = apply_noise(s.noise[1], s.bias[1], s.channels[1], v, 1, dt, normals, cursor)
    else:
        roll, pitch, yaw = euler_from_quat(qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6])
        body = rotate_inverse(rot, qvel[va], qvel[va + 1], qvel[va + 2])
        for i in range(3):
            v[i] = qpos[qa + i]
            v[6 + i] = body[i]
            v[9 + i] = qvel[va + 3 + i]
        v[3], v[4], v[5] = roll, pitch, yaw
    return cursor


@compiled
def poll_sensors(sensors, t, qpos, qvel, qacc, qa, va, normals, cursor, rows, written):
    """After the step that ended at ``t`` [s]: a row (:func:`read_sensor`) into ``rows[written[0]]`` for every
    sensor of the :data:`SENSOR` table ``sensors`` whose sample is due (from :data:`TIME_SLACK` before its
    nominal time), in table order; its next time advanced by whole periods past ``t`` (one sample per step
    even when the step is longer than the period). ``cursor[0]`` and ``written[0]`` advance."""
    for i in range(sensors.shape[0]):
        s = sensors[i]
        if t + TIME_SLACK < s.next_time:
            continue
        row = rows[written[0]]
        row[0] = t
        row[1] = i
        cursor[0] = read_sensor(s, t, t - s.last_time, qpos, qvel, qacc, qa, va, normals, cursor[0], row)
        written[0] += 1
        s.last_time = t
        while s.next_time <= t + TIME_SLACK:
            s.next_time += s.period


#: the int64 context of :func:`sensors_observer`: its table, deviates, their cursor, rows and rows written
CONTEXT_SIZE = 8
_SENSOR_SIZE = SENSOR.itemsize


@observer
def sensors_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`poll_sensors` as an observer of the compiled loop (:mod:`usv_mujoco.physics.callbacks`); its
    context: the table's address and length, the deviates' address and length, the cursor's address, the rows'
    address and capacity, the address of the count written."""
    c = int64_array(context, CONTEXT_SIZE)
    sensors = bytes_at(c[0], c[1] * _SENSOR_SIZE).view(SENSOR)
    normals = float64_array(c[2], c[3])
    cursor = int64_array(c[4], 1)
    rows = float64_array(c[5], (c[6], ROW_WIDTH))
    written = int64_array(c[7], 1)
    qpos = float64_array(qpos_address, qa + 7)
    qvel = float64_array(qvel_address, va + 6)
    qacc = float64_array(qacc_address, va + 6)
    poll_sensors(sensors, t, qpos, qvel, qacc, qa, va, normals, cursor, rows, written)
    return 0
