"""Gazebo plugin file names compared across releases, and numbers read from plugin/sensor tags (the
description readers share them)."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

from usv_mujoco.errors import DescriptionError

__all__ = ["plugin_key", "xml_number"]


def plugin_key(filename: str) -> str:
    """Canonical plugin name: no folder, ``lib`` prefix, ``.so`` suffix or Gazebo release."""
    name = filename.strip().rsplit("/", 1)[-1]
    if name.endswith(".so"):
        name = name[: -len(".so")]
    if name.startswith("lib"):
        name = name[len("lib") :]
    return re.sub(r"^(?:gz-sim|ignition-gazebo)\d*-", "gz-sim-", name)


def xml_number(el: ET.Element | None, tag: str, default, where: str):
    """The finite number in ``el``'s child ``tag``; ``default`` when the tag (or ``el``) is missing or empty."""
    child = el.find(tag) if el is not None else None
    if child is None or child.text is None or not child.text.strip():
        return default
    try:
        value = float(child.text.strip())
    except ValueError:
        raise DescriptionError(f"{where}: <{tag}> must be a number, got {child.text.strip()!r}") from None
    if not math.isfinite(value):
        raise DescriptionError(f"{where}: <{tag}> must be finite, got {child.text.strip()!r}")
    return value
