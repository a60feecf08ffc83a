"""What ``fit`` reconstructs of a run without the controller's own record, as step-like records.

A real hand's recording has joint states and tactile frames only. Replayed through the
controller's perception (:func:`tactile_cli.offline.fit.iter_fits`), each sample gives what
the controller would have recorded: F_k, the contact line d_k, gamma_k, the contact points
P_i,k in W, the mapped points P_i,k^o in O and the circle fits. :func:`reconstruct` turns
those into :class:`ReconstructedStep` records with the fields that Table I's figures
(:mod:`tactile_cli.offline.figures`) and the report's plots read from a
``/manipulation/step`` record, the mode coming from the run's phases
(:class:`~tactile_cli.recording.phases.Timeline`): ``use_curvatures`` True or False inside
a phase, None outside every phase (or without phases). What the recording cannot say is
NaN or None: the target gamma_d, the stage (whether the user's controller used a local
curvature at that iteration).

A circle counts as *used* (``fits[i].used``) when the offline fit is usable, the sample lies
in a phase with local curvatures and the iteration is past the first m (``window``, stage 2
of Algorithm 1): what this tool's controller would have used there. On a recording made by ``simulate`` every field equals the step's (the same
functions on the same measurements; tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Iterator

import numpy as np

_NAN22 = np.full((2, 2), math.nan)
_NAN2 = np.full(2, math.nan)


@dataclass(frozen=True)
class ReconstructedFit:
    """One finger's circle at one iteration, as the plots read it."""

    used: bool  # usable, in a phase with local curvatures
    radius_m: float
    center_o_m: np.ndarray  # (2,), NaN when there is none
    usable: bool = False  # what the controller's rule would accept, whatever the phase


_NO_FIT = ReconstructedFit(False, math.nan, _NAN2)


@dataclass(frozen=True)
class ReconstructedStep:
    """The fields of a step record that a sample's replay gives (see the module docstring)."""

    stamp_ns: int
    iteration: int
    segment: int  # the index of the sample's phase (-1: in none)
    use_curvatures: bool | None  # the phase's mode (None: in no phase)
    force_n: float  # F_k (NaN: no contact line)
    d_m: float
    gamma_rad: float
    p_contact_w: np.ndarray  # (2, 2)
    p_mapped_o: np.ndarray  # (2, 2)
    fits: tuple[ReconstructedFit, ReconstructedFit]
    stage: int | None = None  # unknown: whether the run's controller used a local curvature
    gamma_target_rad: float = math.nan  # unknown: the run's target


def reconstruct(iterations: Iterable, timeline=None, window: int = 30) -> Iterator[ReconstructedStep]:
    """:class:`ReconstructedStep` of each :class:`~tactile_cli.offline.fit.IterationFit`, the
    mode from ``timeline`` (a :class:`~tactile_cli.recording.phases.Timeline`, or None);
    ``window``: m, the iterations before stage 2 (the controller's ``window``)."""
    for it in iterations:
        phase = timeline.at(it.stamp_ns) if timeline is not None else None
        mode = None if phase is None else timeline.phases[phase].use_curvatures
        o = it.obs
        if o is None:
            yield ReconstructedStep(it.stamp_ns, it.iteration, -1 if phase is None else phase, mode, math.nan,
                                    math.nan, math.nan, _NAN22, _NAN22, (_NO_FIT, _NO_FIT))
            continue
        stage2 = bool(mode) and it.iteration > window
        # what the controller had: the causal estimate where the fit is the offline pad smoother
        ests = it.online or it.fits
        fits = tuple(_fit(est, stage2) for est in ests) if ests else (_NO_FIT, _NO_FIT)
        yield ReconstructedStep(it.stamp_ns, it.iteration, -1 if phase is None else phase, mode, float(o.force_n),
                                float(o.d_m), float(o.gamma_rad), np.asarray(o.p_w, dtype=float),
                                np.asarray(o.p_mapped_o, dtype=float), fits)


def _fit(est, with_curvatures: bool) -> ReconstructedFit:
    fit = est.fit
    if not fit.ok:
        return _NO_FIT
    return ReconstructedFit(bool(est.usable and with_curvatures), float(fit.radius_m),
                            np.asarray(fit.center_m, dtype=float), bool(est.usable))
