"""When a free circle fit must refuse: an arc too short for the points' scatter.

A window of 30 mapped contacts spans about 1 mm of rolled arc; on a 15 mm radius its sagitta
is about 0.01 mm, two orders below the 0.5-1 mm scatter of the mapped points of a real pad,
and the free regressions (geometric, hyper, tangent) then return circles several times off
with a small linearised uncertainty (the scatter is correlated from one iteration to the next,
so the residuals look like fewer, larger errors than they are). :func:`refuse_short_arc`
refuses such a fit, with the figures in its reason, by two tests:

* **scatter**: the fitted circle's sagitta over the points' chord, ``h = |k| L^2 / 8``, must be
  ``z`` standard errors of the sagitta the scatter allows: for n points spread along the chord
  with errors of RMS sigma the quadratic term of the curve, and so the sagitta, has a
  standard error of about :data:`SAGITTA_SE` ``sigma / sqrt(n_eff)`` (points uniform on the
  chord), ``n_eff`` the number of independent errors (n shrunk by the residuals' lag-1
  correlation rho, ``n (1 - rho) / (1 + rho)``); ``z = 1.96``: the curvature known to +-100 %
  at 95 %;
* **turn**: with the pad normal's turn relative to the object over the same window (the
  rolling estimate's data, from the joints), the angle the circle subtends over the chord,
  ``|k| L``, must agree with it within ``turn_tolerance`` of it: a mapped path that is smooth
  but bent by the mapping's systematic errors passes the first test and fails this one;
* **side**: with the rolling estimate's sign (the normal turns as on a convex or a concave
  surface), the circle's centre must lie on that side of the contact.

Independent of the fit's own linearised uncertainty. SI units.
"""

from __future__ import annotations

import math

import numpy as np

from .circle import CircleFit, failure

#: standard error of the sagitta per unit residual RMS, for n = 1 (uniform points on the chord)
SAGITTA_SE = 1.0 / (math.sqrt(1.0 / 80.0 - 1.0 / 144.0) * 4.0)
#: the turn test's tolerance: the circle's turn within this share of the pad normal's
TURN_TOLERANCE = 0.5


def effective_count(residuals) -> float:
    """``n (1 - rho) / (1 + rho)``, rho the residuals' lag-1 correlation (clipped to [0, 0.95])."""
    r = np.asarray(residuals, dtype=float)
    n = len(r)
    rr = float(r @ r)
    if n < 3 or not rr > 0:
        return float(n)
    rho = min(max(float(r[1:] @ r[:-1]) / rr, 0.0), 0.95)
    return max(n * (1 - rho) / (1 + rho), 1.0)


def orthogonal_residuals(fit: CircleFit, points) -> np.ndarray:
    """Signed orthogonal distances of the points to the fitted curve, in window order."""
    pts = np.asarray(points, dtype=float)
    w = pts - np.asarray(fit.anchor_m, dtype=float)
    n = np.asarray(fit.normal, dtype=float)
    k = float(fit.curvature_per_m)
    g = k * np.einsum("ij,ij->i", w, w) - 2.0 * (w @ n)
    return g / (1.0 + np.sqrt(np.maximum(1.0 + k * g, 0.0)))


def refuse_short_arc(fit: CircleFit, points, z: float = 1.96, normal_turn_rad: float | None = None,
                     turn_tolerance: float = TURN_TOLERANCE, convex: bool | None = None, contact=None,
                     normal=None) -> CircleFit:
    """``fit`` unchanged, or a failure value whose reason says why the arc is too short.

    ``normal_turn_rad``: how far the pad normal turned relative to the object over the
    window (None: the turn test is not made); ``convex``: whether it turned as on a convex
    surface (None: the side test is not made), with the ``contact`` and its inward
    ``normal`` that say on which side the circle's centre is.
    """
    if not fit.ok:
        return fit
    if convex is not None and contact is not None and normal is not None and fit.curvature_per_m != 0:
        k = float(fit.curvature_per_m)
        if fit.method != "tangent":  # a free fit's curvature is >= 0: its side is where its centre is
            k = math.copysign(k, float((fit.center_m - np.asarray(contact, dtype=float)) @ np.asarray(normal, float)))
        if (k > 0) != convex:
            return failure(fit.method, f"circle {'convex' if k > 0 else 'concave'} where the pad normal turns as on "
                                       f"a {'convex' if convex else 'concave'} surface", fit.n_points)
    pts = np.asarray(points, dtype=float)
    n = np.asarray(fit.normal, dtype=float)
    t = np.array((-n[1], n[0]))
    chord = float(np.ptp((pts - np.asarray(fit.anchor_m, dtype=float)) @ t))
    sagitta = abs(float(fit.curvature_per_m)) * chord * chord / 8.0
    resid = orthogonal_residuals(fit, pts)
    sigma = math.sqrt(float(resid @ resid) / max(len(resid) - 3, 1))
    se = SAGITTA_SE * sigma / math.sqrt(effective_count(resid))
    if not sagitta >= z * se:
        return failure(fit.method, f"arc too short for the scatter (sagitta {sagitta * 1e3:.3f} mm < {z:g} x "
                                   f"{se * 1e3:.3f} mm over a {chord * 1e3:.2f} mm chord)", fit.n_points)
    if normal_turn_rad is not None and math.isfinite(normal_turn_rad):
        turn_fit = abs(float(fit.curvature_per_m)) * chord
        turn = abs(normal_turn_rad)
        if abs(turn_fit - turn) > turn_tolerance * turn:
            return failure(fit.method, f"circle turns {math.degrees(turn_fit):.2f} deg over the chord, the pad normal "
                                       f"{math.degrees(turn):.2f} deg", fit.n_points)
    return fit


def turn_side(normal_window, finger: int) -> bool | None:
    """Whether the pad normal turns as on a convex surface over a window of rows ``(s_m, phi_rad)``
    (the sign of the rolling estimate, ``-sign d(phi)/ds``); None when it cannot say (fewer than 3
    rows, no rolling)."""
    w = np.asarray(normal_window, dtype=float)
    if w.ndim != 2 or len(w) < 3 or not np.isfinite(w).all():
        return None
    sc = w[:, 0] - w[:, 0].mean()
    sxx = float(sc @ sc)
    if not sxx > 0:
        return None
    slope = float(sc @ (w[:, 1] - w[:, 1].mean())) / sxx
    sign = -1.0 if finger == 0 else 1.0  # -FINGER_SIGN (tactile_cli.model.hand)
    return sign * slope > 0 if slope != 0 else None


def normal_turn(normal_window) -> float:
    """How far the pad normal turned relative to the object over a window of rows
    ``(s_m, phi_rad)`` (:func:`tactile_cli.estimation.rolling.normal_angle_o`); nan for fewer than 2 rows."""
    w = np.asarray(normal_window, dtype=float)
    if w.ndim != 2 or len(w) < 2 or not np.isfinite(w[:, 1]).all():
        return math.nan
    return float(np.ptp(w[:, 1]))


__all__ = ["SAGITTA_SE", "TURN_TOLERANCE", "effective_count", "normal_turn", "orthogonal_residuals",
           "refuse_short_arc", "turn_side"]
