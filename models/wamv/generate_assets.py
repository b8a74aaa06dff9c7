"""Generate the WAM-V visual meshes in ``assets/`` (run once; outputs are committed).

    python models/wamv/generate_assets.py

Pontoon: a lofted tube, circular sections of radius r(x) whose centre rises
z(x) towards the bow, closed at both ends. Dimensions from PHYSICS.md §8
(pontoons r ≈ 0.2 m, 4 m long plus bow pieces, hull envelope 5.0 m).
Deck: a flat plate with a raised rim. Both written as byte-stable binary STL.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh

from usv_mujoco.description.meshes import write_binary_stl

HERE = Path(__file__).resolve().parent


def loft(sections: list[tuple[float, float, float]], ring: int = 24) -> trimesh.Trimesh:
    """Closed tube through circular sections ``(x, z_centre, radius)`` along +x."""
    verts = []
    for x, zc, r in sections:
        for k in range(ring):
            a = 2 * math.pi * k / ring
            verts.append((x, r * math.cos(a), zc + r * math.sin(a)))
    n = len(sections)
    faces = []
    for i in range(n - 1):
        for k in range(ring):
            a, b = i * ring + k, i * ring + (k + 1) % ring
            c, d = a + ring, b + ring
            faces += [(a, c, b), (b, c, d)]
    tail = len(verts)
    verts.append((sections[0][0], 0.0, sections[0][1]))
    nose = len(verts)
    verts.append((sections[-1][0], 0.0, sections[-1][1]))
    for k in range(ring):
        faces.append((tail, k, (k + 1) % ring))
        last = (n - 1) * ring
        faces.append((nose, last + (k + 1) % ring, last + k))
    mesh = trimesh.Trimesh(np.array(verts), np.array(faces), process=False)
    mesh.fix_normals()
    return mesh


def pontoon() -> trimesh.Trimesh:
    """One pontoon in its own frame: x from -2.45 (stern) to 2.55 (bow tip)."""
    sections = [(-2.45, 0.20, 0.16), (-2.40, 0.20, 0.20)]
    sections += [(x, 0.20, 0.20) for x in np.linspace(-2.0, 1.4, 5)]
    for s in np.linspace(0.0, 1.0, 9)[1:]:  # bow: radius shrinks, centre rises
        x = 1.4 + 1.15 * s
        sections.append((x, 0.20 + 0.30 * s**1.5, max(0.20 * math.sqrt(1 - s**1.6), 0.02)))
    return loft([(float(x), float(z), float(r)) for x, z, r in sections])


def deck() -> trimesh.Trimesh:
    """Deck plate 1.85 x 1.0 x 0.06 m with a 0.05 m rim, centred on its frame."""
    plate = trimesh.creation.box((1.85, 1.0, 0.06))
    rims = []
    for sx, sy, px, py in (
        (1.85, 0.04, 0, 0.48),
        (1.85, 0.04, 0, -0.48),
        (0.04, 1.0, 0.905, 0),
        (0.04, 1.0, -0.905, 0),
    ):
        rim = trimesh.creation.box((sx, sy, 0.05))
        rim.apply_translation((px, py, 0.055))
        rims.append(rim)
    return trimesh.util.concatenate([plate, *rims])


def main() -> None:
    for name, mesh in (("pontoon", pontoon()), ("deck", deck())):
        write_binary_stl(HERE / "assets" / f"{name}.stl", np.asarray(mesh.vertices), np.asarray(mesh.faces))
        print(f"assets/{name}.stl: {len(mesh.faces)} triangles, extents {np.round(mesh.extents, 3).tolist()} m")


if __name__ == "__main__":
    main()
