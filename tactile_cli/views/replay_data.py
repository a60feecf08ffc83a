"""Array helpers of the rerun views (no rerun here): NaN-filled arrays, closed outlines."""

from __future__ import annotations

import numpy as np


def nan_array(*shape) -> np.ndarray:
    return np.full(shape, np.nan)


def closed(points: np.ndarray) -> np.ndarray:
    return np.concatenate([points, points[:1]])


def curvature_intervals(recording, fit_result) -> tuple[np.ndarray, np.ndarray] | None:
    """(stamps (n,), values (n, 2, 3)): per iteration and finger the used curvature (1/m) and
    its 95 % interval (low, high), nan where none was used; the offline fits' with a
    ``fit_result``, else the controller's (``StepRecord.fits``); None when there are none."""
    if fit_result is not None:
        its = fit_result.iterations
        return np.array([it.stamp_ns for it in its], dtype=np.int64), fit_intervals(its)
    steps = recording.steps
    if not steps:
        return None
    return np.array([s.stamp_ns for s in steps], dtype=np.int64), step_intervals(steps)


def step_intervals(steps) -> np.ndarray:
    """(n, 2, 3): the curvature each step's controller used and its 95 % interval (nan: none)."""
    values = np.full((len(steps), 2, 3), np.nan)
    for k, s in enumerate(steps):
        for i, f in enumerate(s.fits):
            if f.used:
                values[k, i] = (f.curvature_per_m, f.curvature_low_per_m, f.curvature_high_per_m)
    return values


def fit_intervals(its) -> np.ndarray:
    """(n, 2, 3): the curvature each offline iteration uses, +- 1.96 of its standard deviation."""
    from ..estimation.padrolling import Z95

    values = np.full((len(its), 2, 3), np.nan)
    for k, it in enumerate(its):
        for i, est in enumerate(it.fits or ()):
            if est.radius_m is not None:
                kappa, half = 1.0 / est.radius_m, Z95 * float(est.fit.curvature_std_per_m)
                values[k, i] = (kappa, kappa - half, kappa + half)
    return values