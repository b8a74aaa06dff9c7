"""Mesh loading for the URDF → MJCF pipeline.

trimesh reads Collada, STL and OBJ but does not apply Collada's
``<unit meter=...>`` (the VRX 2 hull is in centimetres) nor its
``<up_axis>``; :func:`load_mesh` applies both, so every mesh comes out in
metres, z up. :func:`write_binary_stl` writes a byte-stable binary STL that
MuJoCo reads.
"""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from usv_mujoco.errors import DescriptionError


def collada_unit_and_up(path: Path) -> tuple[float, str]:
    """``(metres per unit, up axis)`` declared in a Collada file's ``<asset>``."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise DescriptionError(f"mesh {path} is not valid Collada XML: {exc}") from None
    meter, up = 1.0, "Z_UP"
    for el in root.iter():
        tag = el.tag.rsplit("}", 1)[-1]
        if tag == "unit" and el.get("meter"):
            try:
                meter = float(el.get("meter", "1"))
            except ValueError:
                raise DescriptionError(f"mesh {path}: bad <unit meter={el.get('meter')!r}>") from None
        elif tag == "up_axis" and el.text:
            up = el.text.strip().upper()
        elif tag in ("library_geometries", "library_visual_scenes"):
            break
    return meter, up


def _up_axis_rotation(up: str) -> np.ndarray:
    if up == "Y_UP":  # +90° about x: y → z
        return np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    if up == "X_UP":  # -90° about y: x → z
        return np.array([[0, 0, -1.0], [0, 1.0, 0], [1.0, 0, 0]])
    return np.eye(3)


def load_mesh(path: Path, scale: tuple[float, float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Load a mesh file as ``(vertices [m] (n, 3), faces (m, 3) int)``, z up.

    Raises:
        DescriptionError: the file is missing, unreadable or holds no triangles.
    """
    import trimesh

    if not path.is_file():
        raise DescriptionError(f"mesh file not found: {path}")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for bad files
        raise DescriptionError(f"cannot read mesh {path}: {exc}") from None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if len(faces) == 0:
        raise DescriptionError(f"mesh {path} has no triangles")
    if path.suffix.lower() == ".dae":
        meter, up = collada_unit_and_up(path)
        vertices = (vertices * meter) @ _up_axis_rotation(up).T
    if scale is not None:
        vertices = vertices * np.asarray(scale, dtype=float)
    return vertices, faces


def write_binary_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Write a binary STL with a fixed header (byte-stable for equal input)."""
    tri = vertices[faces].astype(np.float32)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(lengths > 0, normals / np.where(lengths > 0, lengths, 1), 0).astype(np.float32)
    record = np.zeros(len(faces), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["n"] = normals
    record["v"] = tri
    header = b"usv-mujoco binary STL".ljust(80, b" ")
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        fh.write(header)
        fh.write(struct.pack("<I", len(faces)))
        fh.write(record.tobytes())
