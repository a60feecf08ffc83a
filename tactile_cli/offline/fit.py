"""Offline analysis of a recording: the controller's perception replayed from joints + texels.

:func:`iter_fits` feeds the recorded measurements, one per iteration, through the same
functions the controller runs online (:func:`tactile_cli.controller.step.observe` and
:func:`tactile_cli.controller.step.fit_fingers`): contact points (FK + pad barycenter), forces,
the orientation estimate, rolled distances, the object-frame mapping and the windowed
curvature fits. It needs only the joint states and the tactile frames, so it works on a
recording from a real hand; ``/truth/*``, when present, scores the estimates
(:mod:`tactile_cli.offline.evaluation`), and the controller's own ``/manipulation/step`` record is
checked against the offline circles. :func:`fit_file` does all of it for one file
(``tactile fit``), streaming: it holds one iteration at a time (plus a float per fitted
iteration for the median curvature error against truth), so its memory does not grow with
the recording's length. :func:`fit_recording` keeps every iteration (replay, tests).

The ``pad`` estimate offline (:func:`tactile_cli.estimation.padrolling.offline_curvatures`) uses
past and future frames: :func:`fit_file` reads the recording twice for it (first the
measurements alone, gathered compactly: :func:`pad_inputs`), and an iteration's ``fits`` are
then the offline ones, its ``online`` the controller's own (causal) estimate replayed.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Iterable, Iterator

from ..controller.step import ControllerState, Observation, fit_fingers, normals_o, observe
from ..estimation.circle import CircleFit
from ..estimation.fits import FIT_METHODS, FingerEstimate, usable_radius
from ..estimation.padrolling import OfflineCurvatures, OfflineInputs, offline_curvatures, pad_model
from ..model.pad import ContactRuns, pad_reading
from ..estimation.noslip import FrictionNeeded
from .evaluation import (CurvatureScore, Evaluation, Evaluator, OnlineCheck, OnlineChecker, evaluate, online_check)
from ..model.hand import HandGeometry
from ..model.outcomes import Stop, Termination
from ..model.pad import PadLayout
from ..controller.params import ControllerParams
from ..recording import Advice, Selection, open_recording

__all__ = ["CurvatureScore", "Evaluation", "FitReport", "FitResult", "FitSummary", "IterationFit",
           "OnlineCheck", "evaluate", "fit_file", "fit_recording", "iter_fits", "offline_pad", "online_check",
           "pad_inputs", "refit"]


@dataclass(frozen=True)
class IterationFit:
    """Perception and curvature fits of one iteration (``obs`` None when unusable)."""

    iteration: int
    stamp_ns: int
    obs: Observation | None
    skipped: Stop | None  # why the sample was unusable (None when used)
    fits: tuple[FingerEstimate, ...]  # (f1, f2); () before the window has 3 points
    online: tuple[FingerEstimate, ...] = ()  # the controller's own estimate, where ``fits`` are offline (pad)


@dataclass(frozen=True)
class FitResult:
    method: str
    window: int
    params: ControllerParams
    iterations: tuple[IterationFit, ...]
    pad: OfflineInputs | None = None  # what the offline pad estimate needs (for refit)

    def last_usable(self, finger: int) -> tuple[CircleFit | None, int]:
        """The last fit of a finger that the controller could use, and its iteration."""
        for it in reversed(self.iterations):
            if it.fits and it.fits[finger].usable:
                return it.fits[finger].fit, it.iteration
        return None, -1


def iter_fits(measurements: Iterable, params: ControllerParams, hand: HandGeometry, layout: PadLayout,
              method: str, extra_methods: tuple[str, ...] = (), offline: OfflineCurvatures | None = None,
              gather: OfflineInputs | None = None) -> Iterator[tuple[IterationFit, dict]]:
    """Each iteration's perception and fits, and the fits of ``extra_methods`` on the same
    observation (``{method: fits}``), one at a time.

    ``offline``: the offline ``pad`` curvatures of these measurements (:func:`offline_pad`),
    used where ``pad`` is asked for (the iteration's ``online`` then holds the causal
    estimate); without it ``pad`` is the causal one. ``gather`` collects what
    :func:`offline_pad` needs, as the measurements go by."""
    if method not in FIT_METHODS:
        raise ValueError(f"unknown fit method {method!r}")  # a programming error: the CLI offers FIT_METHODS
    state = ControllerState()
    model = pad_model(params.calibration, hand, layout) if gather is not None else None
    for k, meas in enumerate(measurements):
        state, obs = observe(state, meas, params, hand, layout)
        if gather is not None:
            gather.add(model, meas, -1 if isinstance(obs, Stop) else obs.contact)
        if isinstance(obs, Stop):
            yield IterationFit(k, meas.stamp_ns, None, obs, ()), dict.fromkeys(extra_methods, ())
            continue
        ready = len(obs.windows[0]) >= 3
        fits = tuple(fit_fingers(obs, params, method)) if ready else ()
        online: tuple = ()
        if method == "pad" and offline is not None and ready:
            online, fits = fits, offline_fits(offline, k, obs, params)
        extra = {m: (offline_fits(offline, k, obs, params) if m == "pad" and offline is not None else
                     tuple(fit_fingers(obs, params, m))) if ready else () for m in extra_methods}
        yield IterationFit(obs.k, meas.stamp_ns, obs, None, fits, online), extra


def offline_fits(offline: OfflineCurvatures, k: int, obs: Observation, params: ControllerParams) -> tuple:
    """Both fingers' offline ``pad`` estimates at measurement ``k`` (its observation ``obs``)."""
    normals = normals_o(obs)
    return tuple(usable_radius(offline.fit(k, i, obs.p_mapped_o[i], normals[i]), params.usability, normals[i],
                               obs.p_mapped_o[i]) for i in range(2))


def pad_inputs(measurements: Iterable, params: ControllerParams, hand: HandGeometry,
               layout: PadLayout) -> OfflineInputs:
    """What the offline ``pad`` estimate needs of the measurements, in one pass without the
    perception: each one's readings and its contact (a measurement without contact on a pad
    is -1; a lost contact or readings further apart than ``max_gap_s`` start the next, as
    :func:`tactile_cli.controller.perception.perceive` restarts its windows)."""
    model = pad_model(params.calibration, hand, layout)
    inputs = OfflineInputs.empty()
    contact, last, lost = 0, None, False
    for meas in measurements:
        in1 = pad_reading(meas.texels1, layout, params.contact_threshold_n)[0]
        in2 = pad_reading(meas.texels2, layout, params.contact_threshold_n)[0]
        if not (in1 and in2):
            inputs.add(model, meas, -1)
            lost = last is not None
            continue
        if last is not None and (lost or (meas.stamp_ns - last) * 1e-9 > params.max_gap_s):
            contact += 1
        lost, last = False, meas.stamp_ns
        inputs.add(model, meas, contact)
    return inputs


def offline_pad(inputs: OfflineInputs, params: ControllerParams) -> OfflineCurvatures:
    """The offline ``pad`` curvatures of gathered measurements (:func:`pad_inputs`, or ``gather``
    of :func:`iter_fits`; their hand calibration, hand and pad layout)."""
    return offline_curvatures(inputs.model, inputs, params.pad_kernel_m)


def fit_recording(measurements, params: ControllerParams, hand: HandGeometry, layout: PadLayout,
                  method: str | None = None, window: int | None = None) -> FitResult:
    """Replay measurements through the controller's perception and fit every iteration (all kept)."""
    if window is not None:
        params = replace(params, window=int(window))
    method = method or params.method
    gathered = OfflineInputs.empty()
    its = tuple(it for it, _ in iter_fits(measurements, params, hand, layout, method, gather=gathered))
    result = FitResult(method, params.window, params, its, gathered)
    return refit(result, "pad") if method == "pad" else result


def refit(result: FitResult, method: str) -> FitResult:
    """``result`` with the circle fits redone by ``method``, reusing its observations.

    Identical to ``fit_recording(..., method=method)`` with the same window (the perception,
    90 % of the cost, does not depend on the fit method), in a tenth of the time. ``pad`` is
    the offline estimate when the result holds its inputs (as :func:`fit_recording` makes it).
    """
    if method == "pad" and result.pad is not None:
        offline = offline_pad(result.pad, result.params)
        its = tuple(replace(it, fits=offline_fits(offline, k, it.obs, result.params),
                            online=tuple(fit_fingers(it.obs, result.params, "pad")))
                    if it.fits else it for k, it in enumerate(result.iterations))
        return replace(result, method=method, iterations=its)
    its = tuple(replace(it, fits=tuple(fit_fingers(it.obs, result.params, method)), online=()) if it.fits else it
                for it in result.iterations)
    return replace(result, method=method, iterations=its)


@dataclass
class FitSummary:
    """What ``tactile fit`` reports of the iterations, gathered one at a time (no list of them)."""

    method: str
    window: int
    params: ControllerParams
    n_iterations: int = 0
    n_usable: int = 0
    last: list = field(default_factory=lambda: [(None, -1), (None, -1)])  # (fit, iteration) per finger
    last_points: list = field(default_factory=lambda: [0, 0])  # window lengths of the last usable sample
    needed: FrictionNeeded = field(default_factory=FrictionNeeded)  # the no-slip check (estimation.noslip)
    #: per finger, the usable fits whose circle is concave (curvature < 0) and convex (> 0)
    signs: list = field(default_factory=lambda: [[0, 0], [0, 0]])
    #: per pad, the measurements without contact and the times it lost contact (runs of them)
    contact: ContactRuns = field(default_factory=ContactRuns)
    #: contact gaps after which the curvature windows restarted
    restarts: int = 0

    def add(self, it: IterationFit) -> None:
        self.n_iterations += 1
        if it.skipped is not None and it.skipped.termination is Termination.CONTACT_LOST:
            self.contact.add("pad 1" not in it.skipped.detail, "pad 2" not in it.skipped.detail)
        elif it.obs is not None:
            self.contact.add(True, True)
        if it.obs is None:
            return
        self.restarts += bool(it.obs.restart)
        self.n_usable += 1
        self.needed.add(it.obs.p_w, it.obs.normal_w)
        self.last_points = [len(w) for w in it.obs.windows]
        for i, est in enumerate(it.fits):
            if est.usable:
                self.last[i] = (est.fit, it.iteration)
                k = est.fit.curvature_per_m
                if k < 0 or k > 0:
                    self.signs[i][k > 0] += 1

    def concave(self) -> bool:
        """Whether both fingers' usable fits are mostly concave (at least 5 each): the object
        seen from the wrong side, as when the two pads are read the wrong way round."""
        return all(c >= 5 and c > v for c, v in self.signs)

    def last_usable(self, finger: int) -> tuple[CircleFit | None, int]:
        """The last fit of a finger that the controller could use, and its iteration."""
        return self.last[finger]

    @property
    def friction_needed(self) -> float:
        """The friction coefficient the contacts needed to roll without slip (nan: no sample)."""
        return self.needed.value


@dataclass(frozen=True)
class FitReport:
    """An offline fit of one recording and its checks (``tactile fit``).

    ``truth`` evaluates the chosen method and ``methods`` every method of
    :data:`FIT_METHODS` (None without ``/truth``); ``online`` is None when the recording
    has no ``/manipulation/step`` or the fit does not use the recording's own settings.
    """

    path: object  # pathlib.Path of the recording
    info: object  # tactile_cli.recording.RecordingInfo
    result: FitSummary
    warnings: tuple[str, ...]
    truth: Evaluation | None
    methods: dict[str, Evaluation] | None
    online: OnlineCheck | None


def first_pass(path, selection: Selection | None, params: ControllerParams, info):
    """The offline pad estimate of a recording: a first pass over its measurements (the
    smoother sees every frame, past and future), for :func:`iter_fits`."""
    with open_recording(path, selection, topics="measurements") as first:
        return offline_pad(pad_inputs(first.measurements(), params, info.hand, info.layout), params)


def with_settings(params: ControllerParams, window: int | None = None,
                  joint_stiffness_nm_per_rad: tuple[float, float] | None = None,
                  calibration: dict | None = None) -> ControllerParams:
    """A recording's controller parameters with a fit's own window, joint stiffness and pad
    calibration (None: the recording's)."""
    if window is not None:
        params = replace(params, window=int(window))
    if joint_stiffness_nm_per_rad is not None:
        params = replace(params, joint_stiffness_nm_per_rad=tuple(joint_stiffness_nm_per_rad))
    given = {k: v for k, v in (calibration or {}).items() if v is not None}
    return replace(params, **given) if given else params


def fit_file(path, method: str | None = None, window: int | None = None,
             joint_stiffness_nm_per_rad: tuple[float, float] | None = None, selection: Selection | None = None,
             on_iteration: Callable[[IterationFit], None] | None = None, calibration: dict | None = None) -> FitReport:
    """Read a recording and fit it offline, streaming; ``on_iteration`` sees every iteration.

    ``joint_stiffness_nm_per_rad`` overrides the hand calibration used for the compliance
    compensation (a real hand's recording has none; ``inf`` switches it off); ``calibration``
    (SI values of the pads' calibration fields of :class:`ControllerParams`) the pads'; ``selection``
    says which topics and pads to read and may give the force per count. The metadata's
    assumptions (absent calibration) are the report's first warnings. Raises
    RecordingError (one line naming the file).
    """
    with open_recording(path, selection, topics={"steps", "truth"}) as rec:
        info = rec.info
        recorded = info.controller
        params = with_settings(recorded, window, joint_stiffness_nm_per_rad, calibration)
        given = {k: v for k, v in (calibration or {}).items() if v is not None}
        method = method or params.method
        same_settings = (method == recorded.method and params.window == recorded.window
                         and params.calibration == recorded.calibration
                         and rec.as_recorded)  # the pads and calibration its controller read
        streams = rec.records({"truth", "steps"} if same_settings else {"truth"})
        truth = streams.get("truth")
        checker = OnlineChecker(streams["steps"]) if "steps" in streams and same_settings else None
        others = tuple(m for m in FIT_METHODS if m != method) if truth is not None else ()
        evaluators = {m: Evaluator(params.window) for m in (method, *others)} if truth is not None else {}
        summary = FitSummary(method, params.window, params)
        offline = first_pass(path, selection, params, info) if "pad" in (method, *others) else None
        for it, extra in iter_fits(rec.measurements(), params, info.hand, info.layout, method, others, offline):
            summary.add(it)
            if on_iteration is not None:
                on_iteration(it)
            if checker is not None:
                checker.add(it)
            tr = next(truth, None) if truth is not None else None
            if tr is not None:
                evaluators[method].add(it, tr)
                for m in others:
                    evaluators[m].add(replace(it, fits=extra[m]), tr)
        online = checker.result() if checker is not None else None
        assumed = [a for a in info.assumptions
                   if not (joint_stiffness_nm_per_rad is not None and getattr(a, "about", "") == "joint_stiffness")
                   and not (given and getattr(a, "about", "") == "pad_calibration")]
        warnings = [*assumed, *rec.warnings]
        if info.curvatures == "oracle":
            warnings.append("an oracle run: its controller's stage 2 was given the simulation's true curvatures "
                            "(curvatures = oracle), not estimates; the offline fit estimates them as usual")
        if summary.concave():
            a, b = rec.pads
            warnings.append(Advice(f"both fingers' circles are concave (negative curvature) in most usable fits, as "
                                   f"when the pads are read the wrong way round: are matrices {a} and {b} the distal "
                                   "pads of f1 and f2 in that order?", "pads", f"{b},{a}"))
    results = {m: ev.result() for m, ev in evaluators.items()}
    ok = results and results[method] is not None
    if online is not None and not online.agree:
        warnings.append(f"offline circles differ from the online ones of /manipulation/step (max |difference| "
                        f"{online.max_abs_diff:.3g}, {online.flag_mismatches} flag mismatches, {online.missing} "
                        "missing): was the recording made by another version of the code?")
    return FitReport(rec.path, info, summary, tuple(warnings), results[method] if ok else None,
                     {m: results[m] for m in FIT_METHODS} if ok else None, online)
