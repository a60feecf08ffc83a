"""The no-slip assumption, checked from measurements: the friction a grasp needs.

The rolling estimator (E1) and the object-frame mapping assume that the contacts roll
without slipping. With two opposed contacts, slip is not observable from the fingers: the
tangential slip of either contact is (to first order) perpendicular to the contact line,
exactly where the rolling increment reads a rotation, and the pad's contact motion is
explained as well by a slightly different curvature. Tried on the project's runs with a
plant whose friction is too low (`README`, Limitations), neither the stretch of the
material points along the line, nor the residuals of the normal-rate and circle fits, nor
the mapping's flag separated a slipping run from a rolling one.

What the measurements do tell is what the assumption needs. The squeeze acts along the
contact line P1 -> P2; at an angle alpha from a pad's inward normal its tangential share
is tan(alpha) of its normal share, so the contacts hold only if the friction coefficient
is at least ``tan(alpha)`` (more with the object's weight and inertia, which the hand
does not measure). When a contact slips, the line settles on the friction cone: the
figure then equals the real coefficient, which is how a slipping run shows.

Pure functions of measured contact points and pad normals; SI units and radians.
"""

from __future__ import annotations

import math

import numpy as np


def contact_line_angle_rad(p_contact_w, normal_w) -> float:
    """Largest angle between the contact line and a pad's inward normal (rad).

    Parameters
    ----------
    p_contact_w : array_like, shape (2, 2)
        Contact points of f1 and f2 in W (m).
    normal_w : array_like, shape (2, 2)
        Inward (into the object) unit normals of the pads there.

    Returns
    -------
    float
        ``max(angle(n1, P2 - P1), angle(n2, P1 - P2))``; nan when the contacts coincide or a
        value is not finite.
    """
    p = np.asarray(p_contact_w, dtype=float)
    n = np.asarray(normal_w, dtype=float)
    lx, ly = float(p[1, 0] - p[0, 0]), float(p[1, 1] - p[0, 1])
    norm = math.hypot(lx, ly)
    if not (norm > 0 and math.isfinite(norm) and np.isfinite(n).all()):
        return math.nan
    ex, ey = lx / norm, ly / norm
    worst = 0.0
    for (nx, ny), (dx, dy) in zip(n.tolist(), ((ex, ey), (-ex, -ey))):
        scale = math.hypot(nx, ny)
        if not scale > 0:
            return math.nan
        worst = max(worst, math.acos(max(-1.0, min(1.0, (nx * dx + ny * dy) / scale))))
    return worst


def friction_needed(p_contact_w, normal_w) -> float:
    """The friction coefficient the grasp needs to hold without slip: ``tan`` of
    :func:`contact_line_angle_rad` (nan when it is undefined; inf at 90 deg or more)."""
    angle = contact_line_angle_rad(p_contact_w, normal_w)
    if angle != angle:
        return math.nan
    return math.tan(angle) if angle < 0.5 * math.pi else math.inf


class FrictionNeeded:
    """The largest :func:`friction_needed` over samples given one at a time (nan before any)."""

    def __init__(self) -> None:
        self.value = math.nan

    def add(self, p_contact_w, normal_w) -> None:
        mu = friction_needed(p_contact_w, normal_w)
        if mu == mu and not (self.value >= mu):
            self.value = mu


__all__ = ["FrictionNeeded", "contact_line_angle_rad", "friction_needed"]
