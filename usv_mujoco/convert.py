"""The description pipeline: xacro/URDF → MJCF + parameter sidecar.

``convert_description`` expands the xacro (``xacro`` package), reads the URDF
(``yourdfpy``), loads meshes (``trimesh``; Collada units honoured, ``<up_axis>``
ignored as Gazebo does), fuses the
links into one hull body, reads the Gazebo plugin blocks into
:class:`~usv_mujoco.params.VesselParams`, and writes:

* ``OUT.xml`` — the vessel MJCF (no world),
* ``OUT.params.json`` — the parameters (the loader reads them back),
* ``assets/*.stl`` — the meshes, beside ``OUT.xml``.

Nothing is written until the whole conversion has succeeded and MuJoCo has
compiled the result in memory; then every file is written to a temporary
file and renamed into place, the MJCF last. A failed conversion leaves no
partial output (not even an output folder). Output is byte-stable: converting
twice gives identical bytes.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from usv_mujoco.description import parse_vessel_params
from usv_mujoco.errors import DescriptionError
from usv_mujoco.mjcf import UrdfModel, emit_mjcf, fuse
from usv_mujoco.output import write_bytes
from usv_mujoco.packages import PackageResolver
from usv_mujoco.params import VesselParams
from usv_mujoco.xacro_expand import expand_xacro

ASSET_DIR = "assets"


def params_path_for(mjcf_path: Path) -> Path:
    """Sidecar parameter file of an MJCF file (``X.xml`` → ``X.params.json``)."""
    return mjcf_path.with_name(mjcf_path.stem + ".params.json")


@dataclass(frozen=True)
class ConversionResult:
    mjcf_path: Path
    params_path: Path
    params: VesselParams
    total_mass: float
    com: tuple[float, float, float]
    mesh_files: tuple[Path, ...]


def read_description(path: Path, resolver: PackageResolver, args: Mapping[str, str] | None = None) -> str:
    """URDF text of a ``.xacro`` (expanded) or ``.urdf`` file."""
    if not path.is_file():
        raise DescriptionError(f"description file not found: {path}")
    if path.suffix == ".xacro" or path.name.endswith(".urdf.xacro"):
        return expand_xacro(path, resolver, args)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise DescriptionError(f"cannot read {path}: {exc}") from None
    if "xacro:" in text:  # a .urdf that still needs xacro
        return expand_xacro(path, resolver, args)
    try:
        ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"malformed XML in {path}: {exc}") from None
    return text


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes(path, data)


def _check_writable(out_dir: Path) -> None:
    """Fail early, creating nothing, if ``out_dir`` cannot be created or written."""
    existing = out_dir
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise DescriptionError(f"cannot create output folder {out_dir}: {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise DescriptionError(f"output folder {existing} is not writable")


def _compile_check(mjcf_text: str, assets: Mapping[str, bytes]) -> None:
    """Compile the generated MJCF in memory; a model MuJoCo rejects is never written."""
    import mujoco

    try:
        mujoco.MjModel.from_xml_string(mjcf_text, dict(assets))
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise DescriptionError(f"MuJoCo rejects the converted model: {msg}") from None


def convert_description(
    source: Path,
    output: Path,
    packages: Mapping[str, Path] | None = None,
    args: Mapping[str, str] | None = None,
    search_roots: Sequence[Path] = (),
    collada_up_axis: bool = False,
) -> ConversionResult:
    """Convert ``source`` (xacro or URDF) into ``output`` (MJCF) plus sidecar and assets.

    ``collada_up_axis`` applies Collada ``<up_axis>`` rotations (default off, as Gazebo, whose
    convention the VRX meshes follow).

    Args:
        source: the ``.xacro`` / ``.urdf`` description.
        output: the MJCF file to write (``.xml``); the sidecar and ``assets/``
            go beside it.
        packages: ROS package folders by name (``--package NAME=DIR``).
        args: xacro arguments (``--arg K=V``).
        search_roots: extra folders searched for ``package.xml`` files.

    Raises:
        DescriptionError: one line naming the problem; nothing is written then.
    """
    source = Path(source)
    output = Path(output)
    if output.suffix != ".xml":
        raise DescriptionError(f"output must be an .xml file, got {output}")
    out_dir = output.parent.resolve()
    _check_writable(out_dir)
    resolver = PackageResolver(source, packages, search_roots)
    urdf_text = read_description(source, resolver, args)
    model = UrdfModel(urdf_text)
    name = output.stem
    params = parse_vessel_params(urdf_text, name, model.frame_lookup(), source=source.name)

    final_assets = out_dir / ASSET_DIR
    with tempfile.TemporaryDirectory(prefix="usv-mujoco-convert-") as tmp:
        tmp_assets = Path(tmp) / ASSET_DIR
        body = fuse(model, resolver, source.resolve().parent, tmp_assets, final_assets, collada_up_axis)
        engine_geoms = {}
        for t in params.thrusters:
            links = set(model.engine_links(t.link)) if t.link in model.links else set()
            engine_geoms[t.name] = tuple(g.name for g in body.geoms if g.klass == "visual" and g.link in links)
        params = replace(params, engine_geoms=engine_geoms)
        mjcf_text = emit_mjcf(name, body, params, f"{ASSET_DIR}/")
        mesh_bytes = {name: path.read_bytes() for name, path in body.meshes.items()}
        _compile_check(mjcf_text, {f"{ASSET_DIR}/{body.meshes[n].name}": b for n, b in mesh_bytes.items()})
        written = []
        for mesh_name, mesh_path in sorted(body.meshes.items()):
            target = final_assets / mesh_path.name
            if mesh_path.resolve() != target.resolve():
                _atomic_write(target, mesh_bytes[mesh_name])
            written.append(target)
        _atomic_write(params_path_for(output), params.to_json().encode())
        _atomic_write(output, mjcf_text.encode())
    return ConversionResult(
        mjcf_path=output,
        params_path=params_path_for(output),
        params=params,
        total_mass=body.mass,
        com=tuple(float(c) for c in body.com),  # type: ignore[arg-type]
        mesh_files=tuple(sorted(written)),
    )
