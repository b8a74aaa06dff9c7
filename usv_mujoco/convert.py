"""The description pipeline: xacro/URDF → MJCF + parameter sidecar.

``convert_description`` expands the xacro (``xacro`` package), reads the URDF
(``yourdfpy``), loads meshes (``trimesh``, Collada units honoured), fuses the
links into one hull body, reads the Gazebo plugin blocks into
:class:`~usv_mujoco.params.VesselParams`, and writes:

* ``OUT.xml`` — the vessel MJCF (no world),
* ``OUT.params.json`` — the parameters (the loader reads them back),
* ``assets/*.stl`` — the meshes, beside ``OUT.xml``.

Everything is written to temporary files first and renamed into place, so a
failed conversion leaves no partial output. Output is byte-stable.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from usv_mujoco.description import parse_vessel_params
from usv_mujoco.errors import DescriptionError
from usv_mujoco.mjcf import UrdfModel, emit_mjcf, fuse, short_name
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
    return text


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def convert_description(
    source: Path,
    output: Path,
    packages: Mapping[str, Path] | None = None,
    args: Mapping[str, str] | None = None,
    search_roots: Sequence[Path] = (),
) -> ConversionResult:
    """Convert ``source`` (xacro or URDF) into ``output`` (MJCF) plus sidecar and assets."""
    source = Path(source)
    output = Path(output)
    if output.suffix != ".xml":
        raise DescriptionError(f"output must be an .xml file, got {output}")
    resolver = PackageResolver(source, packages, search_roots)
    urdf_text = read_description(source, resolver, args)
    model = UrdfModel(urdf_text)
    name = output.stem
    params = parse_vessel_params(urdf_text, name, model.frame_lookup(), source=source.name)

    out_dir = output.parent.resolve()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DescriptionError(f"cannot create output folder {out_dir}: {exc}") from None
    if not os.access(out_dir, os.W_OK):
        raise DescriptionError(f"output folder {out_dir} is not writable")
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".convert-") as tmp:
        tmp_assets = Path(tmp) / ASSET_DIR
        body = fuse(model, resolver, source.parent, tmp_assets)
        final_assets = out_dir / ASSET_DIR
        engine_geoms = {}
        for t in params.thrusters:
            links = model.engine_links(t.link) if t.link in model.links else []
            shorts = {short_name(ln) for ln in links}
            engine_geoms[t.name] = tuple(
                g.name for g in body.geoms if g.klass == "visual" and g.name.rsplit("_visual_", 1)[0] in shorts
            )
        params = replace(params, engine_geoms=engine_geoms)
        mjcf_text = emit_mjcf(name, body, params, f"{ASSET_DIR}/")
        written = []
        for mesh_path in body.meshes.values():
            if mesh_path.parent.resolve() == final_assets.resolve():
                written.append(mesh_path)
                continue
            _atomic_write(final_assets / mesh_path.name, mesh_path.read_bytes())
            written.append(final_assets / mesh_path.name)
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
