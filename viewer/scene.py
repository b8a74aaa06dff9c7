"""The viser scene: vessel bodies, steering engines, water, trail, thrust and wind arrows.

Built once from the model; :meth:`VesselScene.update` then only moves frames
and replaces small arrays, inside ``server.atomic()`` so a client applies a
frame's changes together.

Following the boat (:attr:`VesselScene.follow`, on by default) shifts every
top-level node by the boat's horizontal position, so the boat stays at the
scene origin and the water, grid and trail move past it; the cameras are
never touched, so each user orbits and zooms freely and "Reset View" returns
to the initial view of the boat.

Scene tree (world ENU, z up, shifted when following):

* ``/vessel/<body>`` — one frame per body that has visual geoms, posed from
  the simulation (the hull: ``/vessel/hull``, from its free joint; others
  from ``xpos``/``xquat``: the objects in the water too, ``/vessel/object_<name>``, their geoms of
  :data:`~usv_mujoco.world.scene.OBJECT_GROUP`); its geoms are meshes below it, in the body frame;
* ``/vessel/hull/engine_<name>`` — a child frame at the steering pivot (site
  ``engine_<name>``) holding the geoms of ``params.engine_geoms[name]``,
  rotated about its z by the engine angle;
* ``/vessel/hull/thrust_<name>`` — an arrow along the thrust whose head is
  :data:`THRUST_ARROW_LIFT` above the drawn water surface right over the
  propeller point (the force's point of application, under the water, where
  the arrow would be hidden; the shaft trails behind it, clear of the hull),
  ``THRUST_SCALE`` m per N (hidden below 1 N), red for a port thruster, green
  for starboard (the navigation lights' colours), amber on the centreline;
* ``/water`` — the surface grid (fine around the boat, a skirt to the
  horizon), heights from the simulation's own ``elevation(x, y, t)`` times
  :attr:`VesselScene.relief` (1: true scale; the panel says when it is
  exaggerated), following the boat; ``/grid`` — a calm-level reference grid;
* ``/waypoints`` — the waypoints still ahead (spheres) and the legs to them
  from the boat (lines), at the calm water level;
* ``/goals`` — a task's goal poses (:meth:`VesselScene.set_goals`): a mark at
  each and an arrow along its heading;
* ``/lidar`` — a task's last lidar scan, its hits as cyan points (``view --task follow-path``);
* ``/trail`` — line segments through the recent track, :data:`TRAIL_HEIGHT`
  above the drawn surface (as the trail is refreshed): at the waterline, under
  every part of the hull above it; ``/wind`` — an arrow above the boat,
  ``WIND_SCALE`` m per m/s;
* ``/light_ambient``, ``/light_sun`` — lights added to viser's defaults (no
  HDRI environment map: it takes tens of seconds on software WebGL).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat
from usv_mujoco.viewer.geometry import GeomMesh, WaterGrid, visual_meshes
from usv_mujoco.viewer.realtime import Snapshot

if TYPE_CHECKING:
    import viser

__all__ = ["THRUST_SCALE", "WIND_SCALE", "VesselScene", "ray_plane_hit"]

#: Arrow length per newton of thrust [m/N].
THRUST_SCALE = 0.01
#: Arrow length per m/s of wind [m/(m/s)].
WIND_SCALE = 0.3
WIND_ARROW_HEIGHT = 3.0
#: The trail lies this far above the drawn (wavy) surface [m]: clear of it, under the deck and cross beams.
TRAIL_HEIGHT = 0.05
#: Waypoints and task goals are drawn this far above the calm water level [m].
MARK_HEIGHT = 0.2
#: A thrust arrow lies this far above the drawn surface over its propeller [m] (the propeller is under water).
THRUST_ARROW_LIFT = 0.15

WATER_RGB = (38, 110, 160)
TRAIL_RGB = (255, 140, 0)
PORT_RGB, STARBOARD_RGB, CENTRE_RGB = (220, 30, 30), (20, 170, 60), (240, 170, 20)
WAYPOINT_RGB = (255, 230, 0)
GOAL_RGB = (255, 40, 200)
#: the lidar scan's hits
LIDAR_RGB = (0, 255, 255)
#: length of a task goal's heading arrow [m]
GOAL_ARROW = 6.0
WIND_RGB = (240, 240, 255)


def ray_plane_hit(origin, direction, level: float) -> tuple[float, float] | None:
    """x, y where the ray ``origin + k direction`` (k > 0) meets the plane z = ``level``; None if it never does."""
    oz, dz = float(origin[2]), float(direction[2])
    if abs(dz) < 1e-12:
        return None
    k = (level - oz) / dz
    if k <= 0.0:
        return None
    return float(origin[0] + k * direction[0]), float(origin[1] + k * direction[1])


class VesselScene:
    """Scene nodes of one simulated vessel on a viser server.

    Args:
        server: the viser server.
        model: the compiled MjModel.
        params: the vessel's VesselParams (engine_geoms, thruster names).
        hull_body: index of the simulated (free-floating) body.
        water: the water grid (default 60 m, 1 m spacing).
        trail_points: samples of the track shown.
    """

    def __init__(
        self,
        server,
        model: mujoco.MjModel,
        params,
        hull_body: int,
        water: WaterGrid | None = None,
        trail_points: int = 600,
    ) -> None:
        self.server = server
        self.scene = server.scene
        self.model = model
        self.hull_body = hull_body
        self.names = tuple(params.thruster_names)
        self.water = water or WaterGrid()
        self.trail_points = trail_points
        from usv_mujoco.world.scene import OBJECT_GROUP

        #: the vessel's visual geoms and the objects in the water (their bodies' frames follow them)
        self.meshes: list[GeomMesh] = visual_meshes(model) + visual_meshes(model, OBJECT_GROUP)
        self.body_frames: dict[int, viser.FrameHandle] = {}
        self.engine_frames: dict[str, viser.FrameHandle] = {}
        self.mesh_handles: dict[str, viser.MeshHandle] = {}
        self._water_centre: tuple[float, float] | None = None
        self._offset = (0.0, 0.0, 0.0)
        self.water_level = float(params.buoyancy.water_level)
        self._water_t: float | None = None
        self._trail_len = -1
        self._epoch = -1
        self.follow = True
        #: the drawn waves' heights over the true ones (1: true scale)
        self.relief = 1.0
        self._relief_drawn = 1.0
        #: the waypoints drawn (x, y) [m], world ENU
        self.waypoints: list[tuple[float, float]] = []
        #: a task's goal poses (x, y [m], heading [rad]), world ENU
        self.goals: tuple[tuple[float, float, float], ...] = ()
        self.goal_frame = None
        self._waypoints_drawn: list[tuple[float, float]] | None = None
        self._build(params)

    # ---------------------------------------------------------------- build
    def _body_path(self, body_id: int) -> str:
        name = self.model.body(body_id).name or f"body_{body_id}"
        return f"/vessel/{name}"

    def _build(self, params) -> None:
        """The scene's nodes, made once: lights, water, the vessel's meshes, trail and arrows."""
        # Over 80 lines on purpose: the scene graph declared node by node, once (one of the three long functions
        # the layout allows).
        sc = self.scene
        sc.set_up_direction("+z")
        # No HDRI environment map: the default lights alone render at once, also on software
        # WebGL (decoding the HDRI there takes tens of seconds, the scene stays washed out meanwhile).
        sc.configure_environment_map(None)
        sc.add_light_ambient("/light_ambient", intensity=0.6)
        sc.add_light_directional("/light_sun", intensity=1.2, position=(-6.0, -8.0, 12.0))
        self.root_frame = sc.add_frame("/vessel", show_axes=False)
        engine_of = {geom: name for name, geoms in params.engine_geoms.items() for geom in geoms}
        for body in sorted({m.body_id for m in self.meshes}):
            self.body_frames[body] = sc.add_frame(self._body_path(body), show_axes=False)
        pivots = {}
        for name in params.engine_geoms:
            pivots[name] = self._pivot(params, name)
            path = f"{self._body_path(self.hull_body)}/engine_{name}"
            self.engine_frames[name] = sc.add_frame(path, show_axes=False, position=pivots[name])
        for m in self.meshes:
            engine = engine_of.get(m.name) if m.body_id == self.hull_body else None
            verts = np.asarray(m.mesh.vertices, dtype=float)
            if engine is not None:
                path = f"{self._body_path(self.hull_body)}/engine_{engine}/{m.name}"
                verts = verts - pivots[engine]
            else:
                path = f"{self._body_path(m.body_id)}/{m.name}"
            self.mesh_handles[m.name] = sc.add_mesh_simple(
                path,
                vertices=verts,
                faces=np.asarray(m.mesh.faces),
                color=m.rgb255,
                opacity=None if m.rgba[3] >= 0.999 else m.rgba[3],
                flat_shading=m.geom_type in ("box", "mesh"),
            )
        hull = self._body_path(self.hull_body)
        self.thrust_arrows = [
            sc.add_arrows(
                f"{hull}/thrust_{name}",
                points=np.zeros((1, 2, 3)),
                colors=PORT_RGB
                if params.thruster(name).position[1] > 1e-6
                else STARBOARD_RGB
                if params.thruster(name).position[1] < -1e-6
                else CENTRE_RGB,
                shaft_radius=0.03,
                head_radius=0.08,
                head_length=0.2,
                visible=False,
            )
            for name in self.names
        ]
        self.waypoint_legs = sc.add_line_segments(
            "/waypoints", points=np.zeros((1, 2, 3)), colors=WAYPOINT_RGB, thickness=0.06, visible=False
        )
        self.waypoint_marks = sc.add_point_cloud(
            "/waypoints/marks", points=np.zeros((1, 3), np.float32), colors=WAYPOINT_RGB, point_size=0.8,
            point_shape="circle", visible=False, precision="float32",  # world positions: 16 bits is 0.25 m at 500 m
        )  # fmt: skip
        self.wind_arrow = sc.add_arrows(
            "/wind",
            points=np.zeros((1, 2, 3)),
            colors=WIND_RGB,
            shaft_radius=0.05,
            head_radius=0.15,
            head_length=0.4,
            visible=False,
        )
        self.lidar_cloud = sc.add_point_cloud("/lidar", points=np.zeros((1, 3), np.float32), colors=LIDAR_RGB,
                                              point_size=0.12, visible=False)  # fmt: skip
        self.trail = sc.add_line_segments(
            "/trail", points=np.zeros((1, 2, 3)), colors=TRAIL_RGB, thickness=0.08, visible=False
        )
        self.grid = sc.add_grid(
            "/grid",
            width=200.0,
            height=200.0,
            cell_size=5.0,
            section_size=25.0,
            plane="xy",
            infinite_grid=True,
            fade_distance=150.0,
            position=(0.0, 0.0, float(params.buoyancy.water_level) + 0.01),
        )
        w = self.water
        flat = w.vertices(lambda x, y, t: 0.0, (0.0, 0.0), 0.0, float(params.buoyancy.water_level))
        self.water_mesh = sc.add_mesh_simple(
            "/water",
            vertices=flat,
            faces=w.faces,
            color=WATER_RGB,
            opacity=0.8,
            side="front",
            cast_shadow=False,
            receive_shadow=False,
        )
        self.server.initial_camera.position = (-8.0, -6.0, 4.5)
        self.server.initial_camera.look_at = (0.0, 0.0, 0.5)
        self.server.initial_camera.up = (0.0, 0.0, 1.0)

    def _pivot(self, params, name: str) -> np.ndarray:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, f"engine_{name}")
        if sid >= 0:
            return np.array(self.model.site_pos[sid], dtype=float)
        return np.asarray(params.thruster(name).pivot, dtype=float)

    # --------------------------------------------------------------- update
    def set_vessel_visible(self, visible: bool) -> None:
        for frame in self.body_frames.values():
            frame.visible = visible

    def set_goals(self, goals) -> None:
        """Draw a task's goal poses (x, y [m], heading [rad]): a mark and a 6 m heading arrow at each."""
        self.goals = tuple((float(g[0]), float(g[1]), float(g[2])) for g in goals)
        if not self.goals:
            return
        z = self.water_level + MARK_HEIGHT
        marks = np.array([(x, y, z) for x, y, _ in self.goals], np.float32)
        heads = np.array([(x + GOAL_ARROW * np.cos(h), y + GOAL_ARROW * np.sin(h), z) for x, y, h in self.goals],
                         np.float32)  # fmt: skip
        self.goal_frame = self.scene.add_frame("/goals", show_axes=False)
        self.goal_marks = self.scene.add_point_cloud("/goals/marks", points=marks, colors=GOAL_RGB, point_size=0.8,
                                                     point_shape="circle", precision="float32")  # fmt: skip
        self.goal_arrows = self.scene.add_arrows("/goals/headings", points=np.stack([marks, heads], axis=1),
                                                 colors=GOAL_RGB, shaft_radius=0.12, head_radius=0.35,
                                                 head_length=0.9)  # fmt: skip

    def to_world(self, scene_point) -> tuple[float, float, float]:
        """A point of the (followed, shifted) scene in world ENU [m]: what a click on it means."""
        off = self._offset
        return (float(scene_point[0]) - off[0], float(scene_point[1]) - off[1], float(scene_point[2]) - off[2])

    def water_hit(self, ray_origin, ray_direction) -> tuple[float, float] | None:
        """Where a ray in scene coordinates meets the calm water level, in world x, y [m] (None: it does not)."""
        hit = ray_plane_hit(ray_origin, ray_direction, self.water_level)
        return None if hit is None else self.to_world((*hit, self.water_level))[:2]

    def update(self, snap: Snapshot, trail_xy: np.ndarray | None = None) -> None:
        """Move everything to ``snap`` (trail_xy: (k, 2) recent positions, oldest first)."""
        if self.follow:
            self._offset = (-float(snap.position[0]), -float(snap.position[1]), 0.0)
        else:
            self._offset = (0.0, 0.0, 0.0)
        with self.server.atomic():
            off = self._offset
            self.root_frame.position = off
            self.trail.position = off
            self.waypoint_legs.position = off
            if self.goal_frame is not None:
                self.goal_frame.position = off
            self.wind_arrow.position = off
            self.grid.position = (off[0], off[1], self.water_level + 0.01)
            for body, frame in self.body_frames.items():
                if body == self.hull_body:  # the free joint's current pose (xpos lags one step)
                    frame.position = snap.position
                    frame.wxyz = snap.quat
                elif body > 0:
                    frame.position = snap.body_xpos[body]
                    frame.wxyz = snap.body_xquat[body]
            for i, name in enumerate(snap.names):
                engine = self.engine_frames.get(name)
                if engine is not None:
                    engine.wxyz = euler_zyx_to_quat(0.0, 0.0, float(snap.angles[i]))
                self._update_thrust(i, snap)
            self._update_wind(snap)
            self._update_water(snap)
            self._update_waypoints(snap)
            self._update_lidar(snap)
            if trail_xy is not None:
                self._update_trail(snap, trail_xy)

    def _update_thrust(self, i: int, snap: Snapshot) -> None:
        arrow = self.thrust_arrows[i]
        thrust = float(snap.thrust[i])
        if abs(thrust) < 1.0:
            arrow.visible = False
            return
        head = self.above_water(snap, snap.thrust_points[i], THRUST_ARROW_LIFT)
        arrow.points = np.array([[head - THRUST_SCALE * thrust * snap.thrust_directions[i], head]], dtype=np.float32)
        arrow.visible = True

    def drawn_elevation(self, snap: Snapshot):
        """η(x, y, t) [m] of the water as drawn: the simulation's times :attr:`relief`."""
        relief = self.relief
        return snap.elevation if relief == 1.0 else (lambda x, y, t: relief * snap.elevation(x, y, t))

    def above_water(self, snap: Snapshot, point, lift: float) -> np.ndarray:
        """The hull-frame point ``lift`` [m] above the drawn water surface right over the hull-frame ``point``
        [m] (world vertical; hull pose from ``snap``)."""
        rot = quat_to_mat(np.asarray(snap.quat, dtype=float))
        world = snap.position + rot @ np.asarray(point, dtype=float)
        eta = float(np.asarray(self.drawn_elevation(snap)(world[0:1], world[1:2], snap.t)).reshape(-1)[0])
        world[2] = snap.water_level + eta + lift
        return rot.T @ (world - snap.position)

    def _update_wind(self, snap: Snapshot) -> None:
        w = snap.wind_world
        speed = float(np.linalg.norm(w))
        if speed < 0.05:
            self.wind_arrow.visible = False
            return
        base = np.array([snap.position[0], snap.position[1], WIND_ARROW_HEIGHT])
        self.wind_arrow.points = np.array([[base, base + WIND_SCALE * w]], dtype=np.float32)
        self.wind_arrow.visible = True

    def _update_water(self, snap: Snapshot) -> None:
        w = self.water
        centre = w.centre(float(snap.position[0]), float(snap.position[1]))
        waves = snap.waves
        moved = centre != self._water_centre
        off = self._offset
        relief = self.relief
        elevation = self.drawn_elevation(snap)
        if waves and (snap.t != self._water_t or moved or relief != self._relief_drawn):
            self.water_mesh.vertices = w.vertices(elevation, centre, snap.t, snap.water_level)
            self._water_t = snap.t
            self._relief_drawn = relief
        elif not waves and self._water_t is not None:  # waves switched off: flatten once
            self.water_mesh.vertices = w.vertices(elevation, centre, snap.t, snap.water_level)
            self._water_t = None
        self._water_centre = centre
        position = (centre[0] + off[0], centre[1] + off[1], 0.0)
        self.water_mesh.position = position

    def _update_waypoints(self, snap: Snapshot) -> None:
        """The legs from the boat through the waypoints ahead, and a mark on each."""
        points = list(self.waypoints)
        if not points:
            if self._waypoints_drawn:
                self.waypoint_legs.visible = self.waypoint_marks.visible = False
            self._waypoints_drawn = points
            return
        z = self.water_level + MARK_HEIGHT
        path = np.array([[snap.position[0], snap.position[1], z], *((x, y, z) for x, y in points)], np.float32)
        self.waypoint_legs.points = np.stack([path[:-1], path[1:]], axis=1)
        self.waypoint_legs.visible = True
        if points != self._waypoints_drawn:
            self.waypoint_marks.points = path[1:]
            self.waypoint_marks.visible = True
            self._waypoints_drawn = points

    def _update_lidar(self, snap: Snapshot) -> None:
        """The last lidar scan's hits, where they are in the world (shifted with the followed scene): relative to
        the vessel, since viser sends a cloud's points as 16-bit floats (0.25 m steps 500 m from the origin)."""
        points = snap.lidar_points
        if points is None or not len(points):
            self.lidar_cloud.visible = False
            return
        centre = np.asarray(snap.position, float)
        self.lidar_cloud.points = np.asarray(points - centre, np.float32)
        self.lidar_cloud.position = tuple(float(c) for c in centre + np.asarray(self._offset))
        self.lidar_cloud.visible = True

    def _update_trail(self, snap: Snapshot, xy: np.ndarray) -> None:
        xy = xy[-self.trail_points :]
        if snap.epoch != self._epoch:
            self._epoch = snap.epoch
            self._trail_len = -1
        if len(xy) < 2:
            if self._trail_len != 0:
                self.trail.visible = False
                self._trail_len = 0
            return
        eta = self.drawn_elevation(snap)(xy[:, 0], xy[:, 1], snap.t)
        z = snap.water_level + TRAIL_HEIGHT + np.broadcast_to(eta, len(xy))
        pts = np.column_stack([xy, z]).astype(np.float32)
        self.trail.points = np.stack([pts[:-1], pts[1:]], axis=1)
        self.trail.visible = True
        self._trail_len = len(xy)
