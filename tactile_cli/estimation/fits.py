"""Which curvature estimate a finger gets, and when its radius is usable (E8).

* :func:`fit_circle` dispatches a window of mapped points to one circle fit
  (:data:`CIRCLE_FIT_METHODS`).
* :func:`estimate_curvature` is the per-finger estimate of stage 2 for the circle fits of
  the mapped points and ``rolling``, the rate at which the contact normal turns per rolled
  arc (:mod:`tactile_cli.estimation.rolling`); a free fit whose arc is too short for its
  points' scatter is refused with the reason (:mod:`tactile_cli.estimation.refusal`).
  ``pad`` (the rolling estimate with a model of the pads) keeps a memory of its own:
  :mod:`tactile_cli.estimation.padrolling`.
* :class:`UsabilityRule` and :func:`usable_radius` are the one rule that decides whether a
  fit's radius may be used (the controller falls back to the virtual circumference when it
  may not); the controller, ``tactile fit`` and the benchmarks all apply it, each with its
  own thresholds.

SI units; O is the object frame (:mod:`tactile_cli.model.records`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .algebraic import fit_hyper
from .circle import CircleFit
from .geometric import fit_geometric
from .refusal import normal_turn, refuse_short_arc, turn_side
from .rolling import fit_normal_rate, fit_normal_rate_pair
from .tangent import fit_tangent

#: fits of a window of points (the paper's "circular regression" is one of the free ones)
CIRCLE_FIT_METHODS = ("hyper", "geometric", "tangent")
#: curvature estimates stage 2 can use: ``pad``, ``rolling`` and the circle fits
FIT_METHODS = ("pad", "rolling", "tangent", "geometric", "hyper")


def fit_circle(points_m: np.ndarray, method: str, contact_m: np.ndarray | None = None,
               normal: np.ndarray | None = None, contact_std_m: float | None = 0.0) -> CircleFit:
    """Dispatch to :func:`fit_hyper`, :func:`fit_geometric` or :func:`fit_tangent`.

    ``contact_std_m`` is passed to :func:`fit_tangent` (use None when the contact is the
    newest measured point of the window); the free fits ignore it.

    Raises
    ------
    ValueError
        For an unknown method, or "tangent" without ``contact_m`` and ``normal``
        (programming errors; bad data never raise).
    """
    if method == "hyper":
        return fit_hyper(points_m)
    if method == "geometric":
        return fit_geometric(points_m)
    if method == "tangent":
        if contact_m is None or normal is None:
            raise ValueError('method "tangent" needs contact_m and normal')
        return fit_tangent(points_m, contact_m, normal, contact_std_m=contact_std_m)
    raise ValueError(f"unknown fit method {method!r}; expected one of {CIRCLE_FIT_METHODS}")


@dataclass(frozen=True)
class UsabilityRule:
    """When a fit's radius is usable: every test must pass (E8).

    ``ok`` only says that a fit's computation succeeded. A caller that needs a radius also
    requires that the fit's own quality figures say the data determine it:

    * the radius within ``[min_radius_m, max_radius_m]`` (near-flat faces exceed the
      maximum; a 2 mm radius is below the texel pitch);
    * the residual RMS at most ``max_rms_m`` and at most ``max_rms_over_radius`` times the
      radius (on a few degrees of arc at high noise a free fit can return a circle about
      the size of the noise cloud with a small linearised uncertainty);
    * the curvature's 1-sigma uncertainty at most ``max_curvature_rel_std`` of the
      curvature (false for straight edges, k ~ 0, and for short arcs at high noise).

    The controller's defaults are :class:`tactile_cli.controller.params.ControllerParams`'
    ``min_fit_radius_m`` ... ``max_curvature_rel_std``. The fit benchmark uses a stricter
    uncertainty (1/6: accepting only the fits whose curvature came out large selects
    over-estimates when the data barely determine it; at 1/4, 3 % of the 20 deg / 0.5 mm
    free fits still passed with the radius off by more than 50 %, at 1/6 none) and
    ``max_rms_over_radius = 0.1``, with no radius range (:data:`STRICT`).
    """

    min_radius_m: float = 0.002
    max_radius_m: float = 0.25
    max_rms_m: float = 0.5e-3
    max_curvature_rel_std: float = 0.5
    max_rms_over_radius: float = math.inf


#: the fit benchmark's rule: the data must determine the curvature to 6 sigma
STRICT = UsabilityRule(min_radius_m=0.0, max_radius_m=math.inf, max_rms_m=math.inf,
                       max_curvature_rel_std=1.0 / 6.0, max_rms_over_radius=0.1)


@dataclass(frozen=True)
class FingerEstimate:
    """One finger's curvature estimate at one iteration.

    ``radius_m`` is the signed radius (positive: centre on the inward normal at the
    contact) when the fit is usable, else None and ``why`` says why.
    """

    fit: CircleFit
    radius_m: float | None
    why: str

    @property
    def usable(self) -> bool:
        return self.radius_m is not None


def usable_radius(fit: CircleFit, rule: UsabilityRule, normal_o=None, contact_o=None) -> FingerEstimate:
    """Apply ``rule`` to ``fit``: its signed radius, or None and the reason.

    The sign of a free fit (whose curvature is >= 0) is the side of its centre relative to
    the inward normal at the contact (``normal_o``, ``contact_o``); without them it is
    positive. ``tangent``, ``rolling`` and ``pad`` fits carry their sign.
    """
    if not fit.ok:
        return FingerEstimate(fit, None, fit.reason)
    k = float(fit.curvature_per_m)
    if fit.method in ("tangent", "rolling", "pad") or normal_o is None or contact_o is None or k == 0:
        signed_k = k
    else:
        side = float((fit.center_m - contact_o) @ normal_o)
        signed_k = math.copysign(k, side)
    if signed_k == 0 or not math.isfinite(signed_k):
        return FingerEstimate(fit, None, "flat (no finite radius)")
    r = 1.0 / signed_k
    if not rule.min_radius_m <= abs(r) <= rule.max_radius_m:
        return FingerEstimate(fit, None, f"radius {abs(r) * 1e3:.1f} mm out of range")
    if fit.rms_m > rule.max_rms_m:
        return FingerEstimate(fit, None, f"residual {fit.rms_m * 1e3:.2f} mm too large")
    if fit.rms_m > rule.max_rms_over_radius * abs(r):
        return FingerEstimate(fit, None, "residual too large against the radius")
    if not fit.curvature_std_per_m <= rule.max_curvature_rel_std * abs(k):
        return FingerEstimate(fit, None, "curvature too uncertain")
    return FingerEstimate(fit, r, "")


def estimate_curvature(method: str, finger: int, points_o, normal_window, contact_o, normal_o,
                       rule: UsabilityRule) -> FingerEstimate:
    """Stage 2's curvature estimate of one finger (E7, E8) and whether it is usable.

    Parameters
    ----------
    method : one of :data:`FIT_METHODS` but ``pad``.
    finger : 0 (f1) or 1 (f2).
    points_o : (n, 2) window of mapped contact points in O (the circle fits).
    normal_window : (n, 2) rows ``(s_m, phi_rad)`` of the rolling estimate.
    contact_o, normal_o : the current contact and inward normal in O.
    """
    if method == "rolling":
        return usable_radius(fit_normal_rate(normal_window, finger, contact_o, normal_o), rule, normal_o, contact_o)
    # contact_std_m=None: the contact is the newest (noisy) mapped point; count its error
    fit = fit_circle(points_o, method, contact_m=contact_o, normal=normal_o, contact_std_m=None)
    est = usable_radius(fit, rule, normal_o, contact_o)
    if not est.usable:  # the fit's own figures refuse it already (the refusal's tests would not change that)
        return est
    fit = refuse_short_arc(fit, points_o, normal_turn_rad=normal_turn(normal_window),
                           convex=turn_side(normal_window, finger), contact=contact_o, normal=normal_o)
    return usable_radius(fit, rule, normal_o, contact_o)


def estimate_curvature_pair(method: str, points_o, normal_windows, contacts_o, normals_o,
                            rule: UsabilityRule) -> tuple[FingerEstimate, FingerEstimate]:
    """:func:`estimate_curvature` of both fingers (f1, f2), each argument a pair of the
    per-finger ones; ``rolling`` fits both fingers in one pass (:func:`fit_normal_rate_pair`,
    the same numbers)."""
    if method != "rolling":
        return tuple(estimate_curvature(method, i, points_o[i], normal_windows[i], contacts_o[i], normals_o[i], rule)
                     for i in range(2))
    fits = fit_normal_rate_pair(normal_windows, contacts_o, normals_o)
    return tuple(usable_radius(fits[i], rule, normals_o[i], contacts_o[i]) for i in range(2))
