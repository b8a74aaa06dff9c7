"""Mesh loading for the URDF → MJCF pipeline.

trimesh reads Collada, STL and OBJ but does not apply Collada's
``<unit meter=...>`` (the VRX 2 hull is in centimetres); :func:`load_mesh`
applies it, so every mesh comes out in metres.

Collada's ``<up_axis>`` is *not* applied by default: Gazebo's Collada loader
and RViz ignore it (gazebo-classic issue #1305), and descriptions written for
them place their meshes accordingly. VRX's ``sensor_post*.dae`` declare
``Y_UP``, and their collision shapes in VRX line up with the raw, unrotated
vertices. Pass ``apply_up_axis=True`` to rotate a mesh to z up as the
Collada spec says.

:func:`write_binary_stl` writes a byte-stable binary STL that MuJoCo reads.
"""

from __future__ import annotations

import contextlib
import logging
import struct
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from usv_mujoco.errors import DescriptionError

#: Header of every STL written here (80 bytes once padded).
STL_HEADER = b"usv-mujoco binary STL"


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def collada_unit_and_up(path: Path) -> tuple[float, str]:
    """``(metres per unit, up axis)`` declared in a Collada file's top-level ``<asset>``.

    Missing tags take the Collada defaults: 1 m per unit, ``Y_UP``.
    """
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise DescriptionError(f"mesh {path} is not valid Collada XML: {exc}") from None
    meter, up = 1.0, "Y_UP"
    asset = next((c for c in root if _local(c.tag) == "asset"), None)
    if asset is None:
        return meter, up
    for el in asset:
        tag = _local(el.tag)
        if tag == "unit" and el.get("meter"):
            text = el.get("meter", "1")
            try:
                meter = float(text)
            except ValueError:
                raise DescriptionError(f"mesh {path}: bad <unit meter={text!r}>") from None
            if not np.isfinite(meter) or meter <= 0:
                raise DescriptionError(f"mesh {path}: <unit meter={text!r}> must be > 0")
        elif tag == "up_axis" and el.text:
            up = el.text.strip().upper()
    return meter, up


def up_axis_rotation(up: str) -> np.ndarray:
    """Rotation taking a Collada ``up`` convention to z up (spec: right/up/in axes).

    ``Y_UP`` (right +x, up +y, in +z) → ``Z_UP`` (right +x, up +z, in −y):
    +90° about x. ``X_UP`` (right −y, up +x, in +z): x → z, −y → x, z → −y.
    """
    if up == "Y_UP":
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    if up == "X_UP":
        return np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    return np.eye(3)


@contextlib.contextmanager
def quiet_loggers(*names: str) -> Iterator[None]:
    """Silence library loggers (their warnings would reach stderr through logging's last resort)."""
    loggers = [logging.getLogger(n) for n in names]
    saved = [lg.disabled for lg in loggers]
    for lg in loggers:
        lg.disabled = True
    try:
        yield
    finally:
        for lg, was in zip(loggers, saved):
            lg.disabled = was


#: largest mesh file read [bytes] (a hull mesh is a few MB; the VRX hull under 10 MB)
MAX_MESH_BYTES = 256 * 2**20


def load_mesh(
    path: Path,
    scale: tuple[float, float, float] | None = None,
    *,
    apply_up_axis: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Load a mesh file as ``(vertices [m] (n, 3), faces (m, 3) int)``.

    Args:
        path: STL, OBJ or Collada file.
        scale: per-axis scale of the URDF ``<mesh scale>`` (applied after the
            Collada unit); a mirroring scale flips the face winding so normals
            stay outward.
        apply_up_axis: rotate Collada meshes to z up as their ``<up_axis>``
            says (default: ignore it, as Gazebo and RViz do).

    Raises:
        DescriptionError: the file is missing, unreadable or holds no triangles.
    """
    import trimesh

    if not path.is_file():
        raise DescriptionError(f"mesh file not found: {path}")
    size = path.stat().st_size
    if size > MAX_MESH_BYTES:  # before trimesh reads it: a 4 GB file took 106 s and gigabytes to be refused
        raise DescriptionError(f"mesh {path} is {size / 2**20:.0f} MiB, larger than {MAX_MESH_BYTES / 2**20:.0f} "
                               "MiB: refused (a hull mesh is a few MB)")  # fmt: skip
    try:
        with quiet_loggers("trimesh"):
            mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for bad files
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise DescriptionError(f"cannot read mesh {path}: {msg}") from None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        raise DescriptionError(f"mesh {path} has no triangles")
    if path.suffix.lower() == ".dae":
        meter, up = collada_unit_and_up(path)
        vertices = vertices * meter
        if apply_up_axis:
            vertices = vertices @ up_axis_rotation(up).T
    if scale is not None:
        s = np.asarray(scale, dtype=float)
        if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s == 0):
            raise DescriptionError(f"mesh {path}: scale must be 3 finite non-zero numbers, got {scale}")
        vertices = vertices * s
        if np.prod(s) < 0:
            faces = faces[:, ::-1].copy()
    if not np.all(np.isfinite(vertices)):
        raise DescriptionError(f"mesh {path} has non-finite vertices")
    return vertices, faces


def binary_stl_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """Binary STL content with a fixed header (byte-stable for equal input)."""
    tri = np.asarray(vertices)[np.asarray(faces)].astype(np.float32)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(lengths > 0, normals / np.where(lengths > 0, lengths, 1), 0).astype(np.float32)
    record = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["n"] = normals
    record["v"] = tri
    return STL_HEADER.ljust(80, b" ") + struct.pack("<I", len(tri)) + record.tobytes()


def write_binary_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Write a binary STL with a fixed header (byte-stable for equal input)."""
    data = binary_stl_bytes(vertices, faces)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        fh.write(data)
