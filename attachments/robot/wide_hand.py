"""A Panda hand with fingertips mounted further out, for objects wider than the stock
hand's 80 mm stroke (the RA-L 2018 blocksworld's 80 mm cubes).

Franka's hand moves each finger 0-40 mm from the middle, so it holds objects up to 80 mm
wide; the usual remedy for wider parts is custom fingertips set out on the fingers.  Here
each fingertip sits `offset` further out along its finger's axis: the hand holds objects
2 * offset to 80 + 2 * offset mm wide and can no longer close below 2 * offset.  The
URDF is pybullet_data's Panda with the two finger joints' origins moved along their axes
(nothing else changes: links, meshes, limits), written once per offset to the cache
folder of the arm's hulls; its mesh paths point into pybullet_data.

A finger joint value q then leaves a gap of 2 * (q + offset) between the fingertips
(`RobotSpec.finger_offset`, `grasping.finger_opening_for`).
"""

from __future__ import annotations

import os
from pathlib import Path
from xml.etree import ElementTree

from attachments.robot.link_geometry import writable_cache_folder
from attachments.robot.scene import SceneError, resolve_urdf_mesh

FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")


def wide_hand_urdf(stock: Path, offset: float) -> Path:
    """The stock URDF with both finger joints moved `offset` metres out along their axes
    (module docstring); the stock file itself for an offset of 0."""
    if offset <= 0.0:
        return stock
    root = ElementTree.parse(stock).getroot()
    for mesh in root.iter("mesh"):
        mesh.set("filename", str(resolve_urdf_mesh(stock, mesh.get("filename", ""))))
    for name in FINGER_JOINTS:
        joint = root.find(f"joint[@name='{name}']")
        if joint is None:
            raise SceneError(f"{stock}: no finger joint {name!r} to set the fingertips out on")
        origin, axis = joint.find("origin"), joint.find("axis")
        if origin is None or axis is None:
            raise SceneError(f"{stock}: joint {name!r} needs an origin and an axis")
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        direction = [float(v) for v in axis.get("xyz", "0 0 0").split()]
        origin.set("xyz", " ".join(repr(p + offset * d) for p, d in zip(xyz, direction)))
    text = ElementTree.tostring(root, encoding="unicode")
    path = _folder() / f"{stock.stem}-fingertips-{round(offset * 1000.0, 3):g}mm.urdf"
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(text, encoding="utf-8")
        partial.replace(path)  # atomic: a concurrent run reads the old file or the new one
    return path


def _folder() -> Path:
    """``hands`` in the cache folder (`link_geometry.writable_cache_folder`)."""
    return writable_cache_folder("hands", "the wide hand's URDF")
