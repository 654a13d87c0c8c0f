"""Robot description: TIAGo (example-robot-data, ``tiago_no_hand``) plus our Myrmex gripper.

The combined URDF is assembled at run time: TIAGo's ``package://example-robot-data/robots/`` mesh
paths are resolved against the installed example-robot-data (never copied), and the gripper of
``myrmex_gripper.xml`` is attached to ``wrist_ft_tool_link``. The same file loads in Pinocchio
and pybullet.

Frames of the gripper (G = ``gripper_tcp_link``): z_G approach (palm -> fingertips), y_G closing
direction (right pad -> left pad), x_G = y_G x z_G. G lies midway between the pad centres when
the fingers are symmetric, 0.15 m along z_G from the palm origin.
"""

from __future__ import annotations

import hashlib
import os
import sysconfig
from importlib import resources
from pathlib import Path

ARM_JOINTS: tuple[str, ...] = ("torso_lift_joint",) + tuple(f"arm_{i}_joint" for i in range(1, 8))
FINGER_JOINTS: tuple[str, str] = ("gripper_left_finger_joint", "gripper_right_finger_joint")
PAD_LINKS: tuple[str, str] = ("gripper_left_finger_link", "gripper_right_finger_link")
TCP_FRAME = "gripper_tcp_link"
WRIST_FRAME = "wrist_ft_link"
FT_JOINT = "gripper_ft_joint"
PALM_LINK = "gripper_base_link"
GRIPPER_LINKS: tuple[str, ...] = (PALM_LINK, *PAD_LINKS, TCP_FRAME)

PAD_SIZE = 0.08  # m, square sensing surface
PAD_TAXELS = 16
TAXEL_PITCH = PAD_SIZE / PAD_TAXELS  # 5 mm
FINGER_OPEN = 0.045  # m, each finger's q when open
FINGER_LIMIT = 0.05
TCP_FROM_PALM = 0.15  # m along z_G

_ERD_SUBDIR = ("cmeel.prefix", "share", "example-robot-data", "robots")
_PACKAGE_PREFIX = "package://example-robot-data/robots/"


def robots_dir() -> Path:
    """Directory of example-robot-data's ``robots`` folder (env ``PLACE_BY_TOUCH_ROBOTS_DIR`` wins)."""
    env = os.environ.get("PLACE_BY_TOUCH_ROBOTS_DIR")
    candidates = [Path(env)] if env else []
    for key in ("purelib", "platlib"):
        candidates.append(Path(sysconfig.get_paths()[key]).joinpath(*_ERD_SUBDIR))
    for c in candidates:
        if (c / "tiago_description" / "robots" / "tiago_no_hand.urdf").is_file():
            return c
    raise FileNotFoundError(
        "example-robot-data's TIAGo not found (looked in "
        + ", ".join(str(c) for c in candidates)
        + "); install 'example-robot-data' or set PLACE_BY_TOUCH_ROBOTS_DIR"
    )


def gripper_xml() -> str:
    """The gripper's URDF fragment (links and joints, no <robot> element)."""
    return resources.files("motion.description").joinpath("myrmex_gripper.xml").read_text()


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    d = Path(base) / "place_by_touch"
    d.mkdir(parents=True, exist_ok=True)
    return d


def tiago_myrmex_urdf() -> Path:
    """Path of the combined TIAGo + Myrmex gripper URDF (written once per content, cached)."""
    rd = robots_dir()
    tiago = (rd / "tiago_description" / "robots" / "tiago_no_hand.urdf").read_text()
    tiago = tiago.replace(_PACKAGE_PREFIX, str(rd) + "/")
    end = tiago.rindex("</robot>")
    text = tiago[:end] + gripper_xml() + "\n</robot>\n"
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    out = _cache_dir() / f"tiago_myrmex_{digest}.urdf"
    if not out.exists():
        tmp = out.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, out)
    return out
