"""Gazebo plugin file names compared across releases (the description readers share it)."""

from __future__ import annotations

import re

__all__ = ["plugin_key"]


def plugin_key(filename: str) -> str:
    """Canonical plugin name: no folder, ``lib`` prefix, ``.so`` suffix or Gazebo release."""
    name = filename.strip().rsplit("/", 1)[-1]
    if name.endswith(".so"):
        name = name[: -len(".so")]
    if name.startswith("lib"):
        name = name[len("lib") :]
    return re.sub(r"^(?:gz-sim|ignition-gazebo)\d*-", "gz-sim-", name)
