"""Offline analysis of a recording: the controller's perception replayed from joints + texels.

:func:`fit_recording` feeds the recorded measurements, one per iteration, through the same
functions the controller runs online (:func:`tactile_cli.controller.observe` and
:func:`tactile_cli.controller.fit_fingers`): contact points (FK + pad barycenter), forces,
the orientation estimate, rolled distances, the object-frame mapping and the windowed
curvature fits. It needs only ``/joint_states`` and ``/tactile_data``, so it works on a
recording from a real hand; ``/truth/*``, when present, is used to score the estimates.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .controller import ControllerState, Observation, fit_fingers, observe
from .curvature import CircleFit
from .hand import HandGeometry
from .pad import PadLayout
from .params import FIT_METHODS, ControllerParams

PARAM_FIELDS = {f.name for f in fields(ControllerParams)}


def params_from_metadata(metadata: dict[str, dict[str, str]]) -> ControllerParams:
    """The controller parameters a recording was made with (``tactile.run``), else defaults."""
    run = metadata.get("tactile.run", {})
    changes = {}
    for key, text in run.items():
        if key.startswith("controller.") and key[11:] in PARAM_FIELDS:
            try:
                changes[key[11:]] = ast.literal_eval(text)
            except (ValueError, SyntaxError):
                continue
    try:
        return replace(ControllerParams(), **changes)
    except (TypeError, ValueError):
        return ControllerParams()


def hand_from_metadata(metadata: dict[str, dict[str, str]]) -> HandGeometry:
    try:
        return HandGeometry.from_metadata(metadata.get("tactile.hand"))
    except (ValueError, SyntaxError, TypeError):
        return HandGeometry()


def layout_from_metadata(metadata: dict[str, dict[str, str]]) -> PadLayout:
    from .recording import sensor_from_metadata

    sensor = sensor_from_metadata(metadata)
    return PadLayout(pitch_m=sensor["texel_pitch_m"], force_per_count_n=sensor["force_per_count_n"])


@dataclass(frozen=True)
class IterationFit:
    """Perception and curvature fits of one iteration (``obs`` None when unusable)."""

    iteration: int
    stamp_ns: int
    obs: Observation | None
    skipped: str  # why the sample was unusable ("" when used)
    fits: tuple  # ((CircleFit, signed radius or None, why), (...)) for f1, f2; () before the window has 3 points


@dataclass(frozen=True)
class FitResult:
    method: str
    window: int
    params: ControllerParams
    iterations: tuple[IterationFit, ...]

    def last_usable(self, finger: int) -> tuple[CircleFit | None, int]:
        """The last fit of a finger that the controller could use, and its iteration."""
        for it in reversed(self.iterations):
            if it.fits and it.fits[finger][1] is not None:
                return it.fits[finger][0], it.iteration
        return None, -1


def fit_recording(measurements, params: ControllerParams, hand: HandGeometry, layout: PadLayout,
                  method: str | None = None, window: int | None = None) -> FitResult:
    """Replay measurements through the controller's perception and fit every iteration."""
    if window is not None:
        params = replace(params, window=int(window))
    method = method or params.fit_method
    if method not in FIT_METHODS:
        raise ValueError(f"unknown fit method {method!r}")
    state = ControllerState()
    out = []
    for k, meas in enumerate(measurements):
        state, obs = observe(state, meas, params, hand, layout)
        if isinstance(obs, str):
            out.append(IterationFit(k, meas.stamp_ns, None, obs, ()))
            continue
        fits = tuple(fit_fingers(obs, params, method)) if len(obs.windows[0]) >= 3 else ()
        out.append(IterationFit(obs.k, meas.stamp_ns, obs, "", fits))
    return FitResult(method, params.window, params, tuple(out))


def refit(result: FitResult, method: str) -> FitResult:
    """``result`` with the circle fits redone by ``method``, reusing its observations.

    Identical to ``fit_recording(..., method=method)`` with the same window (the perception,
    90 % of the cost, does not depend on the fit method), in a tenth of the time.
    """
    its = tuple(replace(it, fits=tuple(fit_fingers(it.obs, result.params, method))) if it.fits else it
                for it in result.iterations)
    return replace(result, method=method, iterations=its)


def _rot(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def true_points_o(truth) -> np.ndarray:
    """True contact points in O for every truth sample, (n, 2, 2) (nan where no contact)."""
    t0 = truth[0]
    x0, th0 = t0.object_pose[:2], t0.object_pose[2]
    m10 = _rot(-th0) @ (t0.contact_w_m[0] - x0)
    pts = []
    for tr in truth:
        xk, thk = tr.object_pose[:2], tr.object_pose[2]
        pts.append([_rot(th0) @ (_rot(-thk) @ (tr.contact_w_m[i] - xk) - m10) for i in range(2)])
    return np.asarray(pts)


def evaluate(result: FitResult, truth) -> dict:
    """Errors against ground truth: orientation, mapped points, and curvature per finger.

    Returns a dict with ``gamma_rms_deg``, ``gamma_paper_rms_deg`` (Eq. 2), ``mapped_rms_mm``
    (per finger, after removing the constant offset the compliance puts between the
    measured and the true contact), ``curvature`` (per finger: median relative error of the
    fitted curvature against the true local curvature, over the iterations with a fit, and
    the share of iterations whose fit is usable).
    """
    truth = list(truth)
    n = min(len(truth), len(result.iterations))
    if n == 0:
        return {}
    true_o = true_points_o(truth[:n])
    th0 = truth[0].object_pose[2]
    g_err, gp_err, map_err = [], [], []
    curv = {0: [], 1: []}
    usable = {0: 0, 1: 0}
    fitted = 0
    for it, tr, to in zip(result.iterations[:n], truth[:n], true_o):
        if it.obs is None:
            continue
        g_true = tr.object_pose[2] - th0
        g_err.append(it.obs.gamma_rad - g_true)
        gp_err.append(it.obs.gamma_paper_rad - g_true)
        map_err.append(it.obs.p_mapped_o - to)
        if it.fits and it.iteration >= result.window:
            fitted += 1
            for i in range(2):
                fit, r, _ = it.fits[i]
                k_true = 1.0 / tr.contact_radius_m[i] if tr.contact_radius_m[i] > 0 else math.inf
                if r is not None:
                    usable[i] += 1
                if fit.ok and math.isfinite(k_true) and k_true > 0:
                    k_fit = 1.0 / r if r is not None else fit.curvature_per_m
                    curv[i].append(abs(k_fit - k_true) / k_true)
    map_err = np.asarray(map_err)
    rms = lambda e: float(np.degrees(np.sqrt(np.mean(np.square(e))))) if len(e) else math.nan  # noqa: E731
    centred = map_err - map_err.mean(axis=0) if len(map_err) else map_err
    return {
        "gamma_rms_deg": rms(g_err),
        "gamma_paper_rms_deg": rms(gp_err),
        "mapped_rms_mm": [float(np.sqrt(np.mean(np.sum(centred[:, i] ** 2, axis=-1))) * 1e3) if len(centred) else math.nan
                          for i in range(2)],
        "curvature": [
            {"median_rel_error": float(np.median(curv[i])) if curv[i] else math.nan,
             "usable_share": usable[i] / fitted if fitted else math.nan,
             "fits": len(curv[i])}
            for i in range(2)
        ],
    }
