"""Records that cross module boundaries: measurements, controller steps, truth, timing.

Frames and signs (fixed for the whole project):

* ``W``: world frame in the grasp plane, origin at the proximal joint of finger f1,
  x towards the proximal joint of f2, y along the straight fingers away from the palm.
  Angles are counter-clockwise positive.
* ``O``: object frame; at iteration 0 its origin is the contact point P1_0 and its axes
  are those of W; afterwards it rotates with the object by gamma.
* Joint angles follow the SDH2 convention: 0 = straight, positive = closing (towards the
  other finger), for both fingers.

Units are SI throughout (m, N, rad, s); times are integer nanoseconds where named
``*_ns``. Arrays are float64 unless stated otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from .outcomes import Stop

#: Joint order used everywhere inside the project: f1 proximal, f1 distal, f2 proximal,
#: f2 distal (SDH finger 0 joints 12/13 and finger 2 joints 22/23).
JOINT_NAMES = (
    "sdh_finger_12_joint",
    "sdh_finger_13_joint",
    "sdh_finger_22_joint",
    "sdh_finger_23_joint",
)

#: The other SDH2 joints, written to ``/joint_states`` so that the message is the full hand.
KNUCKLE_JOINT = "sdh_knuckle_joint"
THUMB_JOINTS = ("sdh_thumb_2_joint", "sdh_thumb_3_joint")


@dataclass(frozen=True)
class Measurement:
    """What the hand reports at one sample: joint angles and both distal tactile frames.

    Attributes
    ----------
    stamp_ns : int
        Sample time of the joint reading (simulated or driver time), nanoseconds.
    joints_rad : ndarray, shape (4,)
        ``[q11, q12, q21, q22]`` in :data:`JOINT_NAMES` order, rad.
    texels1, texels2 : ndarray of int, shape (13, 6)
        Raw 12-bit counts of the distal pads of f1 and f2; ``texels[y, x]``, row y = 0
        nearest the fingertip.
    tactile_stamp_ns : int or None
        When the tactile frame was taken, if not at ``stamp_ns`` (the DSA controller runs on
        its own clock: a sample pairs the joints with the latest complete frame).
    """

    stamp_ns: int
    joints_rad: np.ndarray
    texels1: np.ndarray
    texels2: np.ndarray
    tactile_stamp_ns: int | None = None

    @property
    def frame_stamp_ns(self) -> int:
        """The tactile frame's own stamp (``stamp_ns`` when it was taken with the joints)."""
        return self.stamp_ns if self.tactile_stamp_ns is None else self.tactile_stamp_ns


@dataclass(frozen=True)
class FingerFit:
    """One finger's circle as used (or rejected) by the controller at one iteration.

    ``curvature_low_per_m`` / ``curvature_high_per_m``: the curvature's 95 % interval (nan
    when there is none); ``oracle``: the curvature was the one given to the controller
    (the simulation's truth at the contact, for the oracle ablation), not its estimate.
    """

    ok: bool
    used: bool
    reason: str
    radius_m: float
    curvature_per_m: float
    center_o_m: np.ndarray  # (2,), nan when there is none
    center_w_m: np.ndarray  # (2,), nan when there is none
    rms_m: float
    curvature_std_per_m: float
    arc_span_rad: float
    n_points: int
    curvature_low_per_m: float = math.nan
    curvature_high_per_m: float = math.nan
    oracle: bool = False


@dataclass(frozen=True)
class StepRecord:
    """The controller's own record of iteration k (topic ``/manipulation/step``).

    Two-element quantities are stacked per finger: row 0 is f1, row 1 is f2.
    """

    stamp_ns: int
    segment: int
    iteration: int
    use_curvatures: bool
    stage: int  # 0 virtual circumference, 1 local curvatures (at least one finger)
    force_n: float  # F_k, mean of both pads
    finger_force_n: np.ndarray  # (2,)
    gamma_rad: float  # estimated gamma_k
    gamma_paper_rad: float  # Eq. (2) value, whatever estimator drives the loop
    gamma_target_rad: float  # gamma_d
    gamma_next_rad: float  # gamma_{k+1}, Eq. (8)
    eps_o_rad: float
    d_m: float
    d_next_m: float
    theta_rad: float  # direction of P1_k -> P2_k in W
    s_m: np.ndarray  # (2,) pad coordinate of each contact
    p_contact_w: np.ndarray  # (2, 2) P_i,k
    normal_w: np.ndarray  # (2, 2) inward (into the object) pad normals at the contacts
    p_star_w: np.ndarray  # (2, 2) P_i*
    p_target_w: np.ndarray  # (2, 2) P_i,k+1
    q_target_rad: np.ndarray  # (4,) Q_k+1
    reachable: bool
    p_mapped_o: np.ndarray  # (2, 2) P_i,k^o
    mapping_flagged: bool
    fits: tuple[FingerFit, FingerFit]
    termination: Stop | None  # None while running, else how the segment ended
    note: str  # fallbacks and other events of this iteration, ";"-separated


@dataclass(frozen=True)
class TruthRecord:
    """Simulation ground truth at one sample (``/truth/*``); never read by the controller."""

    stamp_ns: int
    object_pose: np.ndarray  # (3,) x_m, y_m, theta_rad in W
    contact_w_m: np.ndarray  # (2, 2) true contact points on the object, nan if none
    contact_radius_m: np.ndarray  # (2,) true local radius of curvature there (inf = flat)
    contact_force_n: np.ndarray  # (2,) true normal force on each pad

    def contact_curvature_per_m(self, finger: int) -> float:
        """The true local curvature (1/m) of the outline at a finger's contact: 1 / radius, 0
        on a flat part, inf at a corner (radius 0), nan without a contact."""
        return curvature_of_radius(float(self.contact_radius_m[finger]))


def curvature_of_radius(radius_m: float) -> float:
    """1 / radius: 0 for an infinite radius (flat), inf for 0 (a corner), nan for nan."""
    if radius_m != radius_m:
        return math.nan
    return 1.0 / radius_m if radius_m > 0 else math.inf


@dataclass(frozen=True)
class TimingRecord:
    """Wall-clock cost of one iteration (``/manipulation/timing``), seconds."""

    stamp_ns: int
    iteration: int
    controller_s: float
    physics_s: float
    sensor_s: float
    logging_s: float


class Ending(Enum):
    """How a recording's run ended (``tactile.status`` ``reason``)."""

    COMPLETE = "complete"  # every protocol segment ran (each to its own termination)
    STOPPED = "stopped"  # the run ended before its protocol did: :attr:`RunStatus.stop` says why
    INTERRUPTED = "interrupted"  # a stop signal ended the recording
    ERROR = "error"  # an exception ended the recording: :attr:`RunStatus.error` says which


@dataclass(frozen=True)
class RunStatus:
    """How a run ended, written as metadata ``tactile.status`` when its recording is closed.

    ``complete`` says that the recording was finished by its writer (not the protocol: see
    ``ending``). The counts are None where the writer did not know them (a recording ended
    by a signal or an error before the run's summary existed).
    """

    complete: bool
    ending: Ending
    iterations: int
    stop: Stop | None = None  # the run's end when ``ending`` is STOPPED
    error: str = ""  # the exception when ``ending`` is ERROR
    sim_time_s: float | None = None  # simulated time from the start of the grasp
    segments: int | None = None  # protocol segments run
    segments_reached: int | None = None  # of those, segments that reached their target
    friction_needed: tuple[float, ...] = ()  # per segment run (estimation.noslip)

    @property
    def reason(self) -> str:
        """The recorded text: ``complete``, the stop's text, ``interrupted`` or ``error: ...``."""
        if self.ending is Ending.STOPPED:
            return self.stop.text if self.stop is not None else Ending.STOPPED.value
        if self.ending is Ending.ERROR:
            return f"error: {self.error}" if self.error else "error"
        return self.ending.value

    @classmethod
    def from_reason(cls, complete: bool, reason: str, iterations: int, **counts) -> "RunStatus":
        """The status of a recorded ``reason`` text (the inverse of :attr:`reason`)."""
        text = reason.strip()
        if text == Ending.COMPLETE.value:
            return cls(complete, Ending.COMPLETE, iterations, **counts)
        if text == Ending.INTERRUPTED.value:
            return cls(complete, Ending.INTERRUPTED, iterations, **counts)
        if text == Ending.ERROR.value or text.startswith(Ending.ERROR.value + ": "):
            return cls(complete, Ending.ERROR, iterations, error=text[len("error: "):], **counts)
        return cls(complete, Ending.STOPPED, iterations, stop=Stop.from_text(text), **counts)