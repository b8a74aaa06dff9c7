"""ROS package resolution without ROS: ``$(find pkg)`` and ``package://pkg/...``.

A package is found, in this order:
1. an explicit ``NAME=DIR`` mapping (``--package``);
2. a folder whose ``package.xml`` declares ``<name>NAME</name>``, searched
   upward from the description's folder (each ancestor and its children,
   two levels deep) and inside any extra search roots.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from pathlib import Path

from usv_mujoco.errors import DescriptionError

_MAX_DEPTH = 3


def parse_package_mappings(items: Iterable[str]) -> dict[str, Path]:
    """Parse ``NAME=DIR`` strings; the directory must exist."""
    out: dict[str, Path] = {}
    for item in items:
        name, sep, directory = item.partition("=")
        name = name.strip()
        if not sep or not name or not directory:
            raise DescriptionError(f"--package expects NAME=DIR, got {item!r}")
        path = Path(directory).expanduser()
        if not path.is_dir():
            raise DescriptionError(f"--package {name}: directory {directory!r} does not exist")
        out[name] = path.resolve()
    return out


def _package_name(package_xml: Path) -> str | None:
    try:
        root = ET.parse(package_xml).getroot()
    except (ET.ParseError, OSError):
        return None
    el = root.find("name")
    return el.text.strip() if el is not None and el.text else None


def _scan(root: Path, depth: int, found: dict[str, Path]) -> None:
    try:
        entries = list(os.scandir(root))
    except OSError:
        return
    for entry in entries:
        if entry.name == "package.xml" and entry.is_file():
            name = _package_name(Path(entry.path))
            if name and name not in found:
                found[name] = root.resolve()
    if depth <= 0:
        return
    for entry in sorted(entries, key=lambda e: e.name):
        if entry.is_dir() and not entry.name.startswith("."):
            _scan(Path(entry.path), depth - 1, found)


class PackageResolver:
    """Maps ROS package names to folders."""

    def __init__(
        self,
        start: Path,
        mappings: Mapping[str, Path] | None = None,
        roots: Iterable[Path] = (),
    ) -> None:
        self._mappings = dict(mappings or {})
        self._start = start.resolve()
        self._roots = [Path(r).resolve() for r in roots]
        self._discovered: dict[str, Path] | None = None

    def _discover(self) -> dict[str, Path]:
        if self._discovered is None:
            found: dict[str, Path] = {}
            for root in self._roots:
                _scan(root, _MAX_DEPTH, found)
            here = self._start if self._start.is_dir() else self._start.parent
            for ancestor in [here, *here.parents]:
                _scan(ancestor, 2, found)
                if len(ancestor.parts) <= 2:
                    break
            self._discovered = found
        return self._discovered

    def find(self, name: str) -> Path:
        """Folder of package ``name``; raises DescriptionError naming it if unknown."""
        if name in self._mappings:
            return self._mappings[name]
        found = self._discover().get(name)
        if found is None:
            raise DescriptionError(
                f"unknown ROS package {name!r}: pass --package {name}=DIR "
                "or put a package.xml naming it above the description"
            )
        return found

    def resolve_uri(self, uri: str, base_dir: Path) -> Path:
        """Resolve a mesh filename: ``package://``, ``file://``, absolute or relative."""
        if uri.startswith("package://"):
            rest = uri[len("package://") :]
            name, _, rel = rest.partition("/")
            return self.find(name) / rel
        if uri.startswith("model://"):
            rest = uri[len("model://") :]
            name, _, rel = rest.partition("/")
            return self.find(name) / rel
        if uri.startswith("file://"):
            return Path(uri[len("file://") :])
        path = Path(uri)
        return path if path.is_absolute() else base_dir / path
