"""The base of a box that landed on a side (place_skill.box_faces): pure geometry in G."""

import numpy as np
import pytest

from place_skill.box_faces import base_normal, turning_radius


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@pytest.mark.parametrize("theta", [-1.2, -0.4, 0.0, 0.3, 1.1])
def test_the_base_is_the_face_pair_normal_to_the_pads_and_to_the_landed_side(theta):
    """A box held by two faces (normal y_G), turned in the hand by theta about y_G: its faces'
    normals in G are R_y(theta)'s columns. Landed on the side whose normal is its x axis, the base
    normal is its z axis (up to sign), and the sign puts the base at the far end of the centre of
    mass from G."""
    R = _rot_y(theta)
    x_box, z_box = R[:, 0], R[:, 2]
    for c_along in (0.03, -0.03):
        c_G = c_along * z_box + 0.01 * x_box
        z_p = base_normal(x_box, c_G)
        assert z_p is not None and abs(abs(z_p @ z_box) - 1.0) < 1e-12
        assert c_G @ z_p <= 0.0  # the base (at -z_p from c) is the face farther from G


def test_a_landed_face_not_normal_to_the_pads_gives_no_base():
    """A landed normal 30 deg off perpendicular to the grasp axis is no side of a box held by two
    faces (MAX_SKEW 20 deg); 10 deg off still is."""
    for off, found in ((np.radians(30.0), False), (np.radians(10.0), True)):
        up = np.array([np.cos(off), np.sin(off), 0.0])
        assert (base_normal(up, np.zeros(3)) is not None) is found


def test_the_turning_radius_bounds_every_corner_of_the_section():
    """Half the section's diagonal plus the centre's distance from the grasp axis (its y part does
    not count: the turn is about that axis); every corner of a 20 x 10 cm section around c lies within."""
    c = np.array([0.02, 0.05, -0.01])
    r = turning_radius(c, 0.20, 0.10)
    assert r == pytest.approx(np.hypot(0.02, 0.01) + 0.5 * np.hypot(0.20, 0.10))
    for sx in (-1, 1):
        for sz in (-1, 1):
            corner = c + np.array([sx * 0.10, 0.0, sz * 0.05])
            assert np.hypot(corner[0], corner[2]) <= r + 1e-12
