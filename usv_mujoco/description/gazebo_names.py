"""Gazebo plugin file names compared across releases, and numbers read from plugin/sensor tags (the
description readers share them)."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

from usv_mujoco.errors import DescriptionError

__all__ = ["numbers_of", "plugin_key", "xml_number"]


def plugin_key(filename: str) -> str:
    """Canonical plugin name: no folder, ``lib`` prefix, ``.so`` suffix or Gazebo release."""
    name = filename.strip().rsplit("/", 1)[-1]
    if name.endswith(".so"):
        name = name[: -len(".so")]
    if name.startswith("lib"):
        name = name[len("lib") :]
    return re.sub(r"^(?:gz-sim|ignition-gazebo)\d*-", "gz-sim-", name)


def numbers_of(text: str, n: int, what: str, repeat_one: bool = False) -> tuple[float, ...]:
    """The ``n`` finite numbers of an element's ``text`` (separated by white space); ``repeat_one``: a single
    number stands for all ``n``. ``what`` names the element in the error (a DescriptionError)."""
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        raise DescriptionError(f"{what} must be {n} numbers, got {text.strip()!r}") from None
    if repeat_one and len(values) == 1:
        values = values * n
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise DescriptionError(f"{what} must be {n} finite numbers, got {text.strip()!r}")
    return values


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
