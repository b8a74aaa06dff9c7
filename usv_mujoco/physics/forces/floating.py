"""Floating objects' buoyancy and drag and the animals' trajectory follower, as VRX gives them: the one
definition of each law (VRX_TASKS_MORE.md §3; VRX's ``PolyhedraBuoyancyDrag`` and gz-sim's
``TrajectoryFollower``).

**Buoyancy and drag** of an object of mass m whose buoyancy shape (a sphere, or a closed triangle mesh: a box,
a 20-sided cylinder) of volume V sits at an offset o in its body frame: with the shape's origin
b = p + R o, the water's height there h = level + η(b, t) and its vertical speed w = (η − η_prev)/dt (η_prev
the previous step's, 0 at the start as VRX's), V_s the volume of the shape below the horizontal plane z = h
and c its centroid:

- when V_s > 1e-6 m³: F = −ρ V_s g + c_lin m (V_s/V) ((0, 0, w) − v), v the body origin's world velocity,
  with F_z clamped at 0 from below, acting at c; a torque −m (V_s/V) c_ang L² ω (body axes, L the shape's
  "average length": a box's mean side, a sphere's diameter, a cylinder's (2r + length)/2);
- else nothing (in the air).

A sphere's cap is VRX's closed form (its centroid on the vertical through the centre); a mesh's submerged
volume and centroid are exact for the mesh: each triangle clipped to the part below the plane, the signed
tetrahedra it spans with a point of the plane summed (the cut face lies in the plane and adds nothing).

**Trajectory follower**: the object's waypoints (world x, y) are visited in order, looping or not. With
d = R^T (g − p) the next waypoint in body axes (p's z taken as 0, the waypoint's z 0), range |d| and
bearing atan2(d_y, d_x): within the range tolerance (0.5 m) the next waypoint is taken (the last one of a
list that does not loop is kept) and nothing is pushed that step; else with |bearing| <= 2° a force F
along the body x axis, otherwise a torque ±τ about the body z axis (the bearing's sign). The force acts at
the body origin: gz-sim's ``Link::AddWorldWrench`` applies at the link's origin (the follower's comment says
the CoM), which for a CoM under the origin (VRX's tracking pinger: 0.3 m) balances the drag's pitch moment.

A row of the (n, :data:`FLOAT_COLUMNS`) ``floats`` array holds an object's constants and state (the F_*
columns); ``triangles`` (m, 9) the meshes' triangles (3 vertices, counter-clockwise seen from outside, in the
shape's frame [m]); ``waypoints`` (w, 2) the followers' waypoints [m]. Units SI, world ENU z-up.
"""

from __future__ import annotations

import math

from usv_mujoco.physics.forces.waves import ramped_elevation
from usv_mujoco.physics.frames import cross, rotate, rotate_inverse
from usv_mujoco.physics.jit import compiled

__all__ = [
    "FLOAT_COLUMNS",
    "SHAPE_MESH",
    "SHAPE_SPHERE",
    "follower_wrench",
    "submerged_mesh",
    "submerged_sphere",
    "water_wrench",
]

#: the submerged volume below which an object is in the air [m³] (VRX's)
MIN_SUBMERGED = 1e-6
SHAPE_SPHERE, SHAPE_MESH = 0, 1
#: the columns of a ``floats`` row: MuJoCo's indices, mass and CoM, the buoyancy shape, the water's
#: constants, the follower's constants, then the state (water height, follower's waypoint and how many left)
(F_BODY, F_QA, F_VA, F_MASS, F_COM_X, F_COM_Y, F_COM_Z, F_SHAPE, F_RADIUS, F_TRI0, F_TRIN, F_OFF_X, F_OFF_Y,
 F_OFF_Z, F_VOLUME, F_LENGTH, F_DENSITY, F_LINEAR, F_ANGULAR, F_LEVEL, F_WP0, F_WPN, F_LOOP, F_FORCE, F_TORQUE,
 F_RANGE, F_BEARING, F_HEIGHT, F_WPI, F_WPLEFT) = range(30)  # fmt: skip
FLOAT_COLUMNS = 30


@compiled
def submerged_sphere(radius, x, y, z, level):
    """(volume [m³], centroid x, y, z [m]) of the part of a sphere of ``radius`` centred at (x, y, z) below the
    plane z = ``level`` (VRX's closed form)."""
    h = level - (z - radius)
    if h <= 0.0:
        return 0.0, x, y, z
    lower = -radius
    upper = min(-radius + h, radius)
    volume = (radius * radius * (upper - lower) - (upper**3 / 3.0 - lower**3 / 3.0)) * math.pi
    if volume <= 0.0:
        return 0.0, x, y, z
    moment = (radius * radius / 2.0 * (upper * upper - lower * lower) - (upper**4 - lower**4) / 4.0) * math.pi
    return volume, x, y, z + moment / volume


@compiled
def _tetra(p0x, p0y, level, ax, ay, az, bx, by, bz, cx, cy, cz):
    """(signed volume, its moment x, y, z) of the tetrahedron of (p0x, p0y, level) and the triangle a, b, c."""
    ux, uy, uz = ax - p0x, ay - p0y, az - level
    vx, vy, vz = bx - p0x, by - p0y, bz - level
    wx, wy, wz = cx - p0x, cy - p0y, cz - level
    n = cross(vx, vy, vz, wx, wy, wz)
    volume = (ux * n[0] + uy * n[1] + uz * n[2]) / 6.0
    return (volume, volume * (p0x + ax + bx + cx) / 4.0, volume * (p0y + ay + by + cy) / 4.0,
            volume * (level + az + bz + cz) / 4.0)  # fmt: skip


@compiled
def submerged_mesh(triangles, start, count, r, bx, by, bz, level):
    """(volume [m³], centroid x, y, z [m]) of the part below the plane z = ``level`` of the closed mesh of
    ``count`` triangles from row ``start`` of ``triangles`` (shape frame), placed at (bx, by, bz) with the
    rotation ``r`` (9-tuple, shape → world)."""
    total = mx = my = mz = 0.0
    for i in range(start, start + count):
        t = triangles[i]
        a = rotate(r, t[0], t[1], t[2])
        b = rotate(r, t[3], t[4], t[5])
        c = rotate(r, t[6], t[7], t[8])
        ax, ay, az = a[0] + bx, a[1] + by, a[2] + bz
        bbx, bby, bbz = b[0] + bx, b[1] + by, b[2] + bz
        cx, cy, cz = c[0] + bx, c[1] + by, c[2] + bz
        da, db, dc = az - level, bbz - level, cz - level
        below = (da < 0.0) + (db < 0.0) + (dc < 0.0)
        if below == 0:
            continue
        if below == 3:
            v = _tetra(bx, by, level, ax, ay, az, bbx, bby, bbz, cx, cy, cz)
            total += v[0]
            mx += v[1]
            my += v[2]
            mz += v[3]
            continue
        # turn the cycle (a, b, c) so that a is the odd vertex out: the one below (1 below) or above (2 below)
        for _ in range(3):
            odd = (da < 0.0) if below == 1 else (da >= 0.0)
            if odd:
                break
            ax, ay, az, bbx, bby, bbz, cx, cy, cz = bbx, bby, bbz, cx, cy, cz, ax, ay, az
            da, db, dc = db, dc, da
        sb = da / (da - db)  # where a-b and a-c cross the plane
        sc = da / (da - dc)
        px, py, pz = ax + (bbx - ax) * sb, ay + (bby - ay) * sb, level
        qx, qy, qz = ax + (cx - ax) * sc, ay + (cy - ay) * sc, level
        if below == 1:  # the triangle (a, ab, ac)
            v = _tetra(bx, by, level, ax, ay, az, px, py, pz, qx, qy, qz)
            total += v[0]
            mx += v[1]
            my += v[2]
            mz += v[3]
        else:  # the quadrilateral (ab, b, c, ac)
            v = _tetra(bx, by, level, px, py, pz, bbx, bby, bbz, cx, cy, cz)
            w = _tetra(bx, by, level, px, py, pz, cx, cy, cz, qx, qy, qz)
            total += v[0] + w[0]
            mx += v[1] + w[1]
            my += v[2] + w[2]
            mz += v[3] + w[3]
    if total <= 0.0:
        return 0.0, bx, by, bz
    return total, mx / total, my / total, mz / total


@compiled
def water_wrench(f, triangles, waves, ramp, t, dt, r, px, py, pz, vx, vy, vz, wx, wy, wz, gx, gy, gz):
    """Buoyancy and drag of the object of ``floats`` row ``f`` (module docstring) at time ``t`` [s] after a
    step of ``dt`` [s]: its body origin at (px, py, pz) with rotation ``r`` (body → world), world velocity v,
    body angular velocity w; ``waves`` and ``ramp`` the water's η (:func:`ramped_elevation`), g gravity
    [m/s²]. Updates the water height it remembers (``f[F_HEIGHT]``, η without the level). Returns (force x, y,
    z; torque x, y, z) world axes about the CoM."""
    off = rotate(r, f[F_OFF_X], f[F_OFF_Y], f[F_OFF_Z])
    ox, oy, oz = px + off[0], py + off[1], pz + off[2]
    eta = ramped_elevation(waves, ramp, ox, oy, t)
    water_speed = (eta - f[F_HEIGHT]) / dt
    f[F_HEIGHT] = eta
    level = eta + f[F_LEVEL]
    if f[F_SHAPE] == SHAPE_SPHERE:
        volume, cx, cy, cz = submerged_sphere(f[F_RADIUS], ox, oy, oz, level)
    else:
        volume, cx, cy, cz = submerged_mesh(triangles, int(f[F_TRI0]), int(f[F_TRIN]), r, ox, oy, oz, level)
    if volume <= MIN_SUBMERGED:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    rho_v = f[F_DENSITY] * volume
    partial = f[F_MASS] * volume / f[F_VOLUME]
    drag = f[F_LINEAR] * partial
    fx = -rho_v * gx + drag * (0.0 - vx)
    fy = -rho_v * gy + drag * (0.0 - vy)
    fz = -rho_v * gz + drag * (water_speed - vz)
    fz = max(fz, 0.0)
    com = rotate(r, f[F_COM_X], f[F_COM_Y], f[F_COM_Z])
    arm = cross(cx - (px + com[0]), cy - (py + com[1]), cz - (pz + com[2]), fx, fy, fz)
    k = -partial * f[F_ANGULAR] * f[F_LENGTH] * f[F_LENGTH]
    spin = rotate(r, k * wx, k * wy, k * wz)
    return fx, fy, fz, arm[0] + spin[0], arm[1] + spin[1], arm[2] + spin[2]


@compiled
def follower_wrench(f, waypoints, r, px, py):
    """The trajectory follower's push of ``floats`` row ``f`` at (px, py) [m] with rotation ``r`` (module
    docstring); advances its waypoint (``f[F_WPI]``, ``f[F_WPLEFT]``) when one is reached. Returns (force x,
    y, z; torque x, y, z) world axes about the CoM."""
    n = int(f[F_WPN])
    if n == 0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    goal = waypoints[int(f[F_WP0]) + int(f[F_WPI])]
    d = rotate_inverse(r, goal[0] - px, goal[1] - py, 0.0)
    distance = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if distance <= f[F_RANGE]:
        if f[F_WPLEFT] > 1.0:
            if f[F_LOOP] != 0.0:
                f[F_WPI] = (f[F_WPI] + 1.0) % n
            else:
                f[F_WPI] += 1.0
                f[F_WPLEFT] -= 1.0
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    bearing = math.degrees(math.atan2(d[1], d[0]))
    if abs(bearing) <= f[F_BEARING]:
        push = rotate(r, f[F_FORCE], 0.0, 0.0)
        com = rotate(r, f[F_COM_X], f[F_COM_Y], f[F_COM_Z])
        arm = cross(-com[0], -com[1], -com[2], push[0], push[1], push[2])  # pushed at the body origin
        return push[0], push[1], push[2], arm[0], arm[1], arm[2]
    turn = rotate(r, 0.0, 0.0, math.copysign(f[F_TORQUE], bearing))
    return 0.0, 0.0, 0.0, turn[0], turn[1], turn[2]
