"""The no-slip check (estimation/noslip.py): the friction a grasp needs, from measurements."""

import math

import pytest

from tactile_cli.estimation.noslip import FrictionNeeded, contact_line_angle_rad, friction_needed


def test_the_no_slip_check_is_the_tangent_of_the_contact_line_angle():
    """Issue 13, item 12: the estimator's own figure for its no-slip assumption."""
    p = [[-0.015, 0.0], [0.015, 0.0]]
    assert friction_needed(p, [[1.0, 0.0], [-1.0, 0.0]]) == pytest.approx(0.0, abs=1e-12)
    tilt = math.radians(10.0)
    normals = [[math.cos(tilt), math.sin(tilt)], [-1.0, 0.0]]
    assert contact_line_angle_rad(p, normals) == pytest.approx(tilt)
    assert friction_needed(p, normals) == pytest.approx(math.tan(tilt))
    assert math.isnan(friction_needed([[0.0, 0.0], [0.0, 0.0]], normals))  # contacts coincide
    assert friction_needed(p, [[-1.0, 0.0], [-1.0, 0.0]]) == math.inf  # f1 pushes away from f2
    worst = FrictionNeeded()
    assert math.isnan(worst.value)
    for n in (normals, [[1.0, 0.0], [-1.0, 0.0]], [[math.nan, 0.0], [-1.0, 0.0]]):
        worst.add(p, n)
    assert worst.value == pytest.approx(math.tan(tilt))

