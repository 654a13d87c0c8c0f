"""Robot descriptions: a robot's URDF (from example-robot-data or a file) plus, optionally, our
parallel gripper with two tactile pads, assembled into one URDF that loads in Pinocchio and pybullet.

Nothing here knows a particular robot: the robot profile (``place_skill.robot_profile``) says which
URDF, which links to strip (e.g. the Panda's own hand) and where the gripper attaches.
``package://example-robot-data/robots/`` mesh paths are resolved against the installed
example-robot-data (never copied). The assembled file is cached per content.

Frames of our gripper (G = ``gripper_tcp_link``): z_G approach (palm -> fingertips), y_G closing
direction (right pad -> left pad), x_G = y_G x z_G. G lies midway between the pad surfaces when the
fingers are symmetric; all gripper links share G's axes.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import sysconfig
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np

_ERD_SUBDIR = ("cmeel.prefix", "share", "example-robot-data", "robots")
_PACKAGE_PREFIX = "package://example-robot-data/robots/"
GRIPPERS = ("myrmex_gripper",)


class DescriptionError(ValueError):
    """A robot description cannot be found or assembled."""


def robots_dir() -> Path:
    """example-robot-data's ``robots`` folder (env ``PLACE_BY_TOUCH_ROBOTS_DIR`` wins)."""
    env = os.environ.get("PLACE_BY_TOUCH_ROBOTS_DIR")
    candidates = [Path(env)] if env else []
    for key in ("purelib", "platlib"):
        candidates.append(Path(sysconfig.get_paths()[key]).joinpath(*_ERD_SUBDIR))
    for c in candidates:
        if c.is_dir() and any(c.iterdir()):
            return c
    raise DescriptionError(
        "example-robot-data not found (looked in " + ", ".join(str(c) for c in candidates)
        + "); install 'example-robot-data' or set PLACE_BY_TOUCH_ROBOTS_DIR"
    )


def gripper_xml(name: str = "myrmex_gripper") -> str:
    """A gripper's URDF fragment (links and joints, no <robot> element), with placeholders."""
    if name not in GRIPPERS:
        raise DescriptionError(f"unknown gripper {name!r}; known: {', '.join(GRIPPERS)}")
    return resources.files("motion.description").joinpath(f"{name}.xml").read_text()


@functools.cache
def finger_extent(name: str = "myrmex_gripper") -> tuple[float, float, float, float, float]:
    """(x_lo, x_hi, z_lo, z_hi, thickness), m: the box in G's x-z plane that holds the collision
    boxes of the gripper's finger links (those hung on prismatic joints), and how far they reach
    behind the pad surface along y_G; from the gripper's URDF fragment (parsed once per name)."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring("<robot>" + re.sub(r"\{\w+\}", "0", gripper_xml(name)) + "</robot>")

    def xyz(el) -> np.ndarray:
        o = el.find("origin")
        return np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])

    joints = {j.find("child").get("link"): j for j in root.iter("joint")}  # by child link
    if "gripper_tcp_link" not in joints:
        raise DescriptionError(f"gripper {name!r}: no gripper_tcp_link")
    tcp = xyz(joints["gripper_tcp_link"])
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for link in root.iter("link"):
        j = joints.get(link.get("name"))
        if j is None or j.get("type") != "prismatic":
            continue
        for col in link.iter("collision"):
            box = col.find("geometry/box")
            if box is None:
                raise DescriptionError(f"gripper {name!r}: finger {link.get('name')!r} has a collision that is not a box")
            c = xyz(j) - tcp + xyz(col)
            half = np.array([float(v) for v in box.get("size").split()]) / 2
            lo, hi = np.minimum(lo, c - half), np.maximum(hi, c + half)
    if not np.all(np.isfinite(lo)):
        raise DescriptionError(f"gripper {name!r}: no finger collision boxes")
    return float(lo[0]), float(hi[0]), float(lo[2]), float(hi[2]), float(max(-lo[1], hi[1]))


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    d = Path(base) / "place_by_touch"
    d.mkdir(parents=True, exist_ok=True)
    return d


def _strip(text: str, links: Sequence[str]) -> str:
    """Remove the named links and every joint whose parent or child is one of them."""
    for link in links:
        text, n = re.subn(rf'<link name="{re.escape(link)}"(?:\s*/>|>.*?</link>)', "", text, flags=re.S)
        if n != 1:
            raise DescriptionError(f"link {link!r} to remove not found in the robot URDF")
    for m in list(re.finditer(r"<joint\b.*?</joint>", text, flags=re.S)):
        if any(f'link="{link}"' in m.group(0) for link in links):
            text = text.replace(m.group(0), "")
    return text


def assemble_urdf(
    robot_urdf: str | Path,
    gripper: str | None = "myrmex_gripper",
    attach_link: str = "",
    xyz: Sequence[float] = (0.0, 0.0, 0.0),
    rpy: Sequence[float] = (0.0, 0.0, 0.0),
    remove_links: Sequence[str] = (),
    name: str = "robot",
) -> Path:
    """Path of ``robot_urdf`` with ``remove_links`` stripped and ``gripper`` attached to
    ``attach_link`` at (xyz m, rpy rad); package:// mesh paths of example-robot-data resolved."""
    path = Path(robot_urdf)
    if not path.is_file():
        raise DescriptionError(f"robot URDF {path} not found")
    text = path.read_text()
    if _PACKAGE_PREFIX in text:
        text = text.replace(_PACKAGE_PREFIX, str(robots_dir()) + "/")
    text = _strip(text, remove_links)
    if gripper:
        if f'<link name="{attach_link}"' not in text:
            raise DescriptionError(f"gripper attach link {attach_link!r} not in {path.name}")
        frag = gripper_xml(gripper).replace("{parent}", attach_link)
        frag = frag.replace("{xyz}", " ".join(f"{v:.12g}" for v in xyz)).replace("{rpy}", " ".join(f"{v:.12g}" for v in rpy))
        end = text.rindex("</robot>")
        text = text[:end] + frag + "\n</robot>\n"
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    out = _cache_dir() / f"{name}_{digest}.urdf"
    if not out.exists():
        tmp = out.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, out)
    return out
