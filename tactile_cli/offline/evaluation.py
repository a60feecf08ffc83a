"""Scoring an offline fit: against ground truth (:class:`Evaluator`) and against the circles the
controller used online (:class:`OnlineChecker`), both fed one iteration at a time.

Both hold a few numbers per iteration at most (the curvature errors, for their median), so
a fit streams through them; :func:`evaluate` and :func:`online_check` are the same on
whole lists.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass

import numpy as np

from ..model.geometry import rotation
from ..recording.platform import FLOAT_TOLERANCE

#: Offline and online circles must agree to this (same code, same inputs: measured difference 0).


@dataclass(frozen=True)
class CurvatureScore:
    """One finger's curvature against the truth: median relative error over the iterations
    with a fit, the share of those fits that were usable, and how many were scored; over the
    usable fits alone (where the truth is curved): the median and 90th percentile of the
    relative error, how many, and the share whose 95 % interval (curvature +- 1.96 of its
    standard deviation) holds the truth."""

    median_rel_error: float
    usable_share: float
    fits: int
    used_median_rel_error: float = math.nan
    used_p90_rel_error: float = math.nan
    used_fits: int = 0
    coverage: float = math.nan


@dataclass(frozen=True)
class Evaluation:
    """Errors of an offline fit against ground truth (:class:`Evaluator`)."""

    gamma_rms_deg: float  # the estimator that drove the fit
    gamma_paper_rms_deg: float  # Eq. (2)
    mapped_rms_mm: tuple[float, float]  # after removing the constant offset the compliance puts there
    curvature: tuple[CurvatureScore, CurvatureScore]


class Evaluator:
    """Errors against ground truth, iteration by iteration: orientation, mapped points (in O,
    from the first truth sample), and the curvature per finger over the iterations where the
    controller's stage 2 would fit (``k > m``, as :func:`tactile_cli.controller.step.step`)."""

    def __init__(self, window: int):
        self.window = window
        self._first = None
        self._sq = {"gamma": [0.0, 0], "paper": [0.0, 0]}
        self._map_sum = np.zeros((2, 2))
        self._map_sq = np.zeros(2)
        self._map_n = 0
        self._curv = (array("d"), array("d"))  # 8 bytes per fitted iteration, for the median
        self._used = (array("d"), array("d"))  # the usable fits' relative errors
        self._covered = [0, 0]
        self._usable = [0, 0]
        self._fitted = 0

    def add(self, it, truth) -> None:
        """One iteration (:class:`~tactile_cli.offline.fit.IterationFit`) with its truth sample."""
        if self._first is None:
            t0 = truth
            x0, th0 = t0.object_pose[:2], t0.object_pose[2]
            self._first = (x0, th0, rotation(-th0) @ (t0.contact_w_m[0] - x0))
        if it.obs is None:
            return
        x0, th0, m10 = self._first
        xk, thk = truth.object_pose[:2], truth.object_pose[2]
        true_o = np.array([rotation(th0) @ (rotation(-thk) @ (truth.contact_w_m[i] - xk) - m10) for i in range(2)])
        g_true = thk - th0
        for key, value in (("gamma", it.obs.gamma_rad), ("paper", it.obs.gamma_paper_rad)):
            self._sq[key][0] += (value - g_true) ** 2
            self._sq[key][1] += 1
        err = it.obs.p_mapped_o - true_o
        self._map_sum += err
        self._map_sq += np.sum(err ** 2, axis=-1)
        self._map_n += 1
        if it.fits and it.iteration > self.window:
            self._fitted += 1
            for i in range(2):
                est = it.fits[i]
                k_true = truth.contact_curvature_per_m(i)
                if est.usable:
                    self._usable[i] += 1
                if est.fit.ok and math.isfinite(k_true) and k_true > 0:
                    k_fit = 1.0 / est.radius_m if est.usable else est.fit.curvature_per_m
                    self._curv[i].append(abs(k_fit - k_true) / k_true)
                    if est.usable:
                        self._used[i].append(abs(k_fit - k_true) / k_true)
                        self._covered[i] += abs(k_fit - k_true) <= 1.959963984540054 * est.fit.curvature_std_per_m

    def result(self) -> Evaluation | None:
        """The scores (None when no iteration was given)."""
        if self._first is None:
            return None

        def rms_deg(key):
            total, n = self._sq[key]
            return math.degrees(math.sqrt(total / n)) if n else math.nan

        mapped = (math.nan, math.nan)
        if self._map_n:  # RMS about the mean error: sqrt(E|e|^2 - |E e|^2)
            mean = self._map_sum / self._map_n
            mapped = tuple(float(math.sqrt(max(self._map_sq[i] / self._map_n - float(mean[i] @ mean[i]), 0.0)) * 1e3)
                           for i in range(2))
        scores = tuple(CurvatureScore(float(np.median(self._curv[i])) if self._curv[i] else math.nan,
                                      self._usable[i] / self._fitted if self._fitted else math.nan,
                                      len(self._curv[i]),
                                      float(np.median(self._used[i])) if self._used[i] else math.nan,
                                      float(np.percentile(self._used[i], 90)) if self._used[i] else math.nan,
                                      len(self._used[i]),
                                      self._covered[i] / len(self._used[i]) if self._used[i] else math.nan)
                       for i in range(2))
        return Evaluation(rms_deg("gamma"), rms_deg("paper"), mapped, scores)


def evaluate(result, truth) -> Evaluation | None:
    """:class:`Evaluator` over a whole :class:`~tactile_cli.offline.fit.FitResult` and its truth
    (paired by position); None without truth samples."""
    ev = Evaluator(result.window)
    for it, tr in zip(result.iterations, truth):
        ev.add(it, tr)
    return ev.result()


@dataclass(frozen=True)
class OnlineCheck:
    """Offline circles against the online ones of ``/manipulation/step`` (:class:`OnlineChecker`).

    They agree when the flags match and every value is within the cross-platform tolerance
    (:data:`tactile_cli.recording.platform.FLOAT_TOLERANCE`: ``|a - b| <= atol + rtol max(|a|, |b|)``):
    a recording made on another CPU is replayed with floats that may differ by an ulp."""

    compared: int
    flag_mismatches: int
    missing: int
    max_abs_diff_radius_m: float
    max_abs_diff_curvature_per_m: float
    max_abs_diff_center_o_m: float
    max_rel_diff: float = 0.0
    rtol: float = FLOAT_TOLERANCE[0]
    atol: float = FLOAT_TOLERANCE[1]
    beyond: int = 0  # values outside the tolerance
    oracle: int = 0  # circles the controller was given (the oracle ablation), not compared

    @property
    def max_abs_diff(self) -> float:
        return max(self.max_abs_diff_radius_m, self.max_abs_diff_curvature_per_m, self.max_abs_diff_center_o_m)

    @property
    def agree(self) -> bool:
        """Vacuously true with no online fit."""
        return self.flag_mismatches == 0 and self.missing == 0 and self.beyond == 0


class OnlineChecker:
    """The circles of ``/manipulation/step`` against the offline ones at the same stamps.

    Every online fit that was computed (``n_points > 0``) is compared: the ok/used flags must
    match and radius, curvature and centre (O) must agree within ``tol``; a circle the
    controller was given (``oracle``: the ablation's true curvature) is not an estimate to
    compare, only counted (``oracle``). Steps and iterations come in stamp order (a merge,
    no table of either).
    """

    def __init__(self, steps, tol: tuple[float, float] = FLOAT_TOLERANCE):
        self._steps = iter(steps)
        self._next = next(self._steps, None)
        self.rtol, self.atol = tol
        self.worst = {"radius_m": 0.0, "curvature_per_m": 0.0, "center_o_m": 0.0}
        self.worst_rel = 0.0
        self.compared = self.flags = self.missing = self.beyond = self.oracle = 0

    def add(self, it) -> None:
        """One offline iteration (in stamp order)."""
        while self._next is not None and self._next.stamp_ns <= it.stamp_ns:
            step, self._next = self._next, next(self._steps, None)
            self._compare(step, it if step.stamp_ns == it.stamp_ns else None)

    def _compare(self, step, it) -> None:
        for i, online in enumerate(step.fits):
            if online.oracle:  # given, not estimated
                self.oracle += 1
                continue
            if online.n_points == 0:  # stage 1, curvatures off or an unusable sample: no fit online
                continue
            fits = (it.online or it.fits) if it is not None else ()  # the causal estimate where fits are offline
            if not fits:
                self.missing += 1
                continue
            est = fits[i]
            self.compared += 1
            if bool(est.fit.ok) != bool(online.ok) or est.usable != bool(online.used):
                self.flags += 1
                continue
            if est.fit.ok:
                for key, a, b in (("radius_m", est.fit.radius_m, online.radius_m),
                                  ("curvature_per_m", est.fit.curvature_per_m, online.curvature_per_m),
                                  ("center_o_m", est.fit.center_m, online.center_o_m)):
                    diff, rel, beyond = _differences(a, b, self.rtol, self.atol)
                    self.worst[key] = max(self.worst[key], diff)
                    self.worst_rel = max(self.worst_rel, rel)
                    self.beyond += beyond

    def result(self) -> OnlineCheck:
        while self._next is not None:  # steps after the last iteration: their fits are missing
            step, self._next = self._next, next(self._steps, None)
            self._compare(step, None)
        w = self.worst
        return OnlineCheck(self.compared, self.flags, self.missing, w["radius_m"], w["curvature_per_m"],
                           w["center_o_m"], self.worst_rel, self.rtol, self.atol, self.beyond, self.oracle)


def online_check(steps, result, tol: tuple[float, float] = FLOAT_TOLERANCE) -> OnlineCheck:
    """:class:`OnlineChecker` over a whole :class:`~tactile_cli.offline.fit.FitResult`."""
    checker = OnlineChecker(sorted(steps, key=lambda s: s.stamp_ns), tol)
    for it in result.iterations:
        checker.add(it)
    return checker.result()


def _differences(a, b, rtol: float, atol: float) -> tuple[float, float, int]:
    """(largest |a - b|, largest |a - b| / max(|a|, |b|), how many values lie beyond the tolerance)."""
    a, b = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
    same = (a == b) | (np.isnan(a) & np.isnan(b))  # inf == inf and nan "==" nan count as equal
    with np.errstate(invalid="ignore"):
        diff = np.where(same, 0.0, np.abs(a - b))
        scale = np.maximum(np.abs(a), np.abs(b))
        rel = np.where(same, 0.0, diff / np.where(scale > 0, scale, 1.0))
        beyond = int(np.count_nonzero(~same & ~(diff <= atol + rtol * scale)))
    return float(np.max(diff, initial=0.0)), float(np.max(rel, initial=0.0)), beyond