"""A free circle fit that knows when it cannot fit: an arc too short for its points' scatter is refused."""

import math

import numpy as np

from tactile_cli.estimation.circle import CircleFit
from tactile_cli.estimation.fits import UsabilityRule, estimate_curvature, fit_circle
from tactile_cli.estimation.refusal import normal_turn, refuse_short_arc, turn_side


def _arc(radius, length, n, noise, rng):
    a = np.linspace(0.0, length / radius, n)
    return np.c_[radius * np.sin(a), radius - radius * np.cos(a)] + rng.normal(0.0, noise, (n, 2))


def test_an_ill_posed_circle_is_refused_with_a_reason():
    """1 mm of a 15 mm radius (sagitta 0.008 mm) under 0.3 mm of scatter: the free fit returns a
    circle the size of the noise cloud; refused, the pad normal's turn in the reason."""
    rng = np.random.default_rng(1)
    r = 0.015
    pts = _arc(r, 1e-3, 30, 0.3e-3, rng)
    fit = fit_circle(pts, "geometric")
    assert fit.ok and abs(1 / fit.curvature_per_m - r) > 0.5 * r  # the free fit is far off ...
    out = refuse_short_arc(fit, pts, normal_turn_rad=1e-3 / r)
    assert isinstance(out, CircleFit) and not out.ok and ("pad normal" in out.reason or "sagitta" in out.reason)
    flat = np.c_[np.linspace(0, 1e-3, 30), rng.normal(0.0, 0.3e-3, 30)]  # noise about a short flat face
    fit = fit_circle(flat, "geometric")  # a circle about the noise cloud; the pad normal did not turn
    out = refuse_short_arc(fit, flat, normal_turn_rad=1e-4)
    assert fit.ok and not out.ok and "the pad normal" in out.reason


def test_a_well_posed_arc_is_kept_and_a_wrong_turn_or_side_refused():
    rng = np.random.default_rng(2)
    r = 0.015
    pts = _arc(r, 1.5 * r, 30, 1e-5, rng)  # 86 deg of arc, 0.01 mm scatter
    fit = fit_circle(pts, "geometric")
    assert refuse_short_arc(fit, pts).ok and math.isclose(fit.curvature_per_m, 1 / r, rel_tol=0.01)
    assert not refuse_short_arc(fit, pts, normal_turn_rad=0.5).ok  # the normal turned 0.5 rad, the circle 1.5
    assert refuse_short_arc(fit, pts, normal_turn_rad=1.5).ok
    contact, inward = pts[-1], (fit.center_m - pts[-1]) / np.linalg.norm(fit.center_m - pts[-1])
    assert refuse_short_arc(fit, pts, convex=True, contact=contact, normal=inward).ok
    concave = refuse_short_arc(fit, pts, convex=False, contact=contact, normal=inward)
    assert not concave.ok and "convex where the pad normal turns as on a concave surface" in concave.reason


def test_the_controller_estimate_refuses_the_free_fits_and_keeps_the_rolling_one():
    """stage 2's estimate: the free fits of a short noisy window are refused with the reason, the
    rolling estimate of the same window is not affected by the refusal."""
    rng = np.random.default_rng(3)
    r = 0.015
    pts = _arc(r, 1e-3, 30, 0.3e-3, rng)
    s = np.linspace(0.02, 0.021, 30)
    normals = np.c_[s, -(s - 0.02) / r]  # rows (s, phi): f1's normal turns as on a convex 15 mm arc
    assert turn_side(normals, 0) is True and math.isclose(normal_turn(normals), 1e-3 / r)
    contact, normal = pts[-1], np.array((0.0, 1.0))
    for method in ("geometric", "hyper", "tangent"):
        est = estimate_curvature(method, 0, pts, normals, contact, normal, UsabilityRule())
        assert not est.usable and (not est.fit.ok or "too uncertain" in est.why or "out of range" in est.why)
    rolling = estimate_curvature("rolling", 0, pts, normals, contact, normal, UsabilityRule())
    assert rolling.usable and math.isclose(1 / rolling.radius_m, 1 / r, rel_tol=1e-9)
