"""What the rerun views show, prepared as arrays (no rerun here): perception and circles.

Per iteration, from the controller's ``/manipulation/step`` record or, for a recording
without one (a real hand) or on request, from an offline fit
(:class:`tactile_cli.offline.fit.FitResult`). SI units, frames W and O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Perception:
    """Per-iteration perception, from the steps or else from an offline fit (SI, frame W/O)."""

    stamps_ns: np.ndarray  # (n,)
    p_w: np.ndarray  # (n, 2, 2)
    normal_w: np.ndarray  # (n, 2, 2)
    finger_force_n: np.ndarray  # (n, 2)
    force_n: np.ndarray  # (n,)
    gamma_rad: np.ndarray  # (n,)
    gamma_paper_rad: np.ndarray  # (n,)
    p_mapped_o: np.ndarray  # (n, 2, 2)


@dataclass(frozen=True)
class Circles:
    """Per-iteration circles of both fingers; nan where there is none."""

    stamps_ns: np.ndarray  # (n,)
    center_w: np.ndarray  # (n, 2, 2)
    radius_w: np.ndarray  # (n, 2) radius of the world circle (used fits only)
    center_o: np.ndarray  # (n, 2, 2)
    radius_o: np.ndarray  # (n, 2)
    used: np.ndarray  # (n, 2) bool
    label: str  # "online (controller)" or "offline <method>, window m"
    offline_method: str | None = None  # None for the controller's own circles


def nan_array(*shape) -> np.ndarray:
    return np.full(shape, np.nan)


def perception(recording, fit_result) -> Perception | None:
    steps = recording.steps
    if steps:
        stack = lambda name: np.array([getattr(s, name) for s in steps], dtype=float)  # noqa: E731
        return Perception(np.array([s.stamp_ns for s in steps], dtype=np.int64),
                           stack("p_contact_w"), stack("normal_w"), stack("finger_force_n"),
                           stack("force_n"), stack("gamma_rad"), stack("gamma_paper_rad"),
                           stack("p_mapped_o"))
    if fit_result is None:
        return None
    its = [it for it in fit_result.iterations if it.obs is not None]
    if not its:
        return None
    stack = lambda name: np.array([getattr(it.obs, name) for it in its], dtype=float)  # noqa: E731
    return Perception(np.array([it.stamp_ns for it in its], dtype=np.int64), stack("p_w"),
                       stack("normal_w"), stack("finger_force_n"), stack("force_n"),
                       stack("gamma_rad"), stack("gamma_paper_rad"), stack("p_mapped_o"))


def online_circles(steps) -> Circles | None:
    if not steps:
        return None
    n = len(steps)
    cw, rw, co, ro = nan_array(n, 2, 2), nan_array(n, 2), nan_array(n, 2, 2), nan_array(n, 2)
    used = np.zeros((n, 2), dtype=bool)
    for k, s in enumerate(steps):
        for i, f in enumerate(s.fits):
            r = abs(f.radius_m)
            if not math.isfinite(r):
                continue
            if np.all(np.isfinite(f.center_w_m)):
                cw[k, i], rw[k, i] = f.center_w_m, r
            if np.all(np.isfinite(f.center_o_m)):
                co[k, i], ro[k, i] = f.center_o_m, r
            used[k, i] = f.used
    return Circles(np.array([s.stamp_ns for s in steps], dtype=np.int64), cw, rw, co, ro, used,
                    "online (controller)")


def offline_circles(fit_result) -> Circles:
    its = fit_result.iterations
    n = len(its)
    cw, rw, co, ro = nan_array(n, 2, 2), nan_array(n, 2), nan_array(n, 2, 2), nan_array(n, 2)
    used = np.zeros((n, 2), dtype=bool)
    for k, it in enumerate(its):
        if it.obs is None or not it.fits:
            continue
        for i, est in enumerate(it.fits):
            fit, r = est.fit, est.radius_m
            if r is not None:
                cw[k, i] = it.obs.p_w[i] + r * it.obs.normal_w[i]
                rw[k, i] = abs(r)
                used[k, i] = True
            if fit.ok and fit.curvature_per_m != 0 and math.isfinite(fit.curvature_per_m):
                co[k, i], ro[k, i] = fit.center_m, fit.radius_m
    return Circles(np.array([it.stamp_ns for it in its], dtype=np.int64), cw, rw, co, ro, used,
                    f"offline {fit_result.method}, window {fit_result.window}", fit_result.method)


def closed(points: np.ndarray) -> np.ndarray:
    return np.concatenate([points, points[:1]])


def curvature_intervals(recording, fit_result) -> tuple[np.ndarray, np.ndarray] | None:
    """(stamps (n,), values (n, 2, 3)): per iteration and finger the used curvature (1/m) and
    its 95 % interval (low, high), nan where none was used; the offline fits' with a
    ``fit_result``, else the controller's (``StepRecord.fits``); None when there are none."""
    from ..estimation.padrolling import Z95

    if fit_result is not None:
        its = fit_result.iterations
        values = np.full((len(its), 2, 3), np.nan)
        for k, it in enumerate(its):
            for i, est in enumerate(it.fits):
                if est.radius_m is not None:  # the signed curvature used, +- 1.96 of its standard deviation
                    kappa, half = 1.0 / est.radius_m, Z95 * float(est.fit.curvature_std_per_m)
                    values[k, i] = (kappa, kappa - half, kappa + half)
        return np.array([it.stamp_ns for it in its], dtype=np.int64), values
    steps = recording.steps
    if not steps:
        return None
    values = np.full((len(steps), 2, 3), np.nan)
    for k, s in enumerate(steps):
        for i, f in enumerate(s.fits):
            if f.used:
                values[k, i] = (f.curvature_per_m, f.curvature_low_per_m, f.curvature_high_per_m)
    return np.array([s.stamp_ns for s in steps], dtype=np.int64), values
