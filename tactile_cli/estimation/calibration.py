"""Hand calibration: what the pad-model estimator must be told about a hand (never read from a simulator's state).

A user measures these for their hand and sets them (TOML, command line: the keys of
:data:`CALIBRATION_SPECS`, in the units written there); a simulated run takes its plant's
nominal figures , which is what a user who calibrated the simulated hand
well would have: the pads' response and static map and the joints' stiffness, but not the
per-texel gain spread, offsets and noise the simulated pads draw. Each plant profile says
what that is for its hand (:meth:`tactile_cli.plant.profile.Profile.hand_calibration`).

* :class:`PadResponse`: how a pad's reading follows a held load: two first-order lags in
  series (``t1_s``, ``t2_s``) and creep (a share of the held load that grows by
  ``creep_rate_per_s`` of the reading per second at first and saturates over
  ``creep_time_s``). Measured by loading a pad with a weight and fitting its step response.
* :class:`PadStatics`: how a settled contact reads: the rubber spreads a contact along the
  pad (Gaussian, ``spread_m``); a texel responds above ``dead_zone_pa`` with
  ``gain_counts_per_pa``, plus a no-load offset of ``offset_counts`` on average; counts below
  ``threshold_counts`` read 0. Measured by pressing a probe at known places of the pad.
* the joints' stiffness (proximal, distal), N m/rad: the links' deflection under the contact
  force (measured against a rigid stop).

SI units inside; :data:`CALIBRATION_SPECS` gives each its key and paper unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..specs import ParamSpec


@dataclass(frozen=True)
class PadResponse:
    """The pads' response (hand calibration); a time constant of 0 removes that lag,
    ``creep_rate_per_s = 0`` the creep."""

    t1_s: float = 0.0
    t2_s: float = 0.0
    creep_rate_per_s: float = 0.0
    creep_time_s: float = 30.0

    def __post_init__(self) -> None:
        for name in ("t1_s", "t2_s", "creep_rate_per_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not (isinstance(self.creep_time_s, (int, float)) and math.isfinite(self.creep_time_s)
                and self.creep_time_s > 0):
            raise ValueError(f"creep_time_s must be a finite number > 0, got {self.creep_time_s!r}")

    @property
    def instant(self) -> bool:
        """Whether the pads report the load at once (nothing to undo)."""
        return self.t1_s == 0 and self.t2_s == 0 and self.creep_rate_per_s == 0


@dataclass(frozen=True)
class PadStatics:
    """The pads' static map (hand calibration): see the module docstring. ``spread_m = 0``:
    no static map (the barycenter is taken as the contact)."""

    spread_m: float = 0.0
    dead_zone_pa: float = 0.0
    gain_counts_per_pa: float = 1.0
    offset_counts: float = 0.0
    threshold_counts: float = 0.0

    @property
    def identity(self) -> bool:
        return self.spread_m == 0


@dataclass(frozen=True)
class HandCalibration:
    """Everything the estimators are told about a hand (see the module docstring)."""

    joint_stiffness_nm_per_rad: tuple[float, float] = (40.0, 8.0)
    response: PadResponse = PadResponse()
    statics: PadStatics = PadStatics()


#: nothing known of the pads (they report the load at once, the barycenter is the contact) and
#: the first simulated hand's joints: what a controller outside a run or a recording assumes
UNCALIBRATED = HandCalibration()

_K = 1e3
#: the hand calibration as users set it: key, SI field of :class:`~tactile_cli.controller.params.ControllerParams`,
#: unit. Every value may be left unset (None): the hand's nominal figure then 
CALIBRATION_SPECS = (
    ParamSpec("joint_stiffness", "joint_stiffness_nm_per_rad", "pair", 1.0, "N m/rad",
              "hand calibration: joint stiffness (proximal, distal) for the compliance compensation",
              "the simulated hand's nominal joints; inf,inf: none", above=0, finite=False, optional=True),
    ParamSpec("pad_lag_slow_s", "pad_lag_slow_s", "float", 1.0, "s", "hand calibration: the pads' slow lag T1",
              "the simulated pads' nominal step response", low=0, high=10, optional=True),
    ParamSpec("pad_lag_fast_s", "pad_lag_fast_s", "float", 1.0, "s", "hand calibration: the pads' fast lag T2",
              "the simulated pads' nominal step response", low=0, high=10, optional=True),
    ParamSpec("pad_creep_rate_per_s", "pad_creep_rate_per_s", "float", 1.0, "1/s",
              "hand calibration: the pads' creep, relative drift per second of a held load",
              "the simulated pads' nominal creep", low=0, high=1, optional=True),
    ParamSpec("pad_creep_time_s", "pad_creep_time_s", "float", 1.0, "s",
              "hand calibration: time over which the pads' creep saturates", "the simulated pads' nominal creep",
              above=0, high=1e4, optional=True),
    ParamSpec("pad_spread_mm", "pad_spread_m", "float", 1e-3, "mm",
              "hand calibration: the pad rubber's spread of a contact (0: no static map)",
              "the simulated pads' nominal rubber", low=0, high=20, optional=True),
    ParamSpec("pad_dead_zone_kpa", "pad_dead_zone_pa", "float", _K, "kPa",
              "hand calibration: pressure below which a texel does not respond", "the simulated pads' nominal",
              low=0, optional=True),
    ParamSpec("pad_gain_counts_per_kpa", "pad_gain_counts_per_pa", "float", 1.0 / _K, "counts/kPa",
              "hand calibration: texel gain", "the simulated pads' nominal", above=0, optional=True),
    ParamSpec("pad_offset_counts", "pad_offset_counts", "float", 1.0, "counts",
              "hand calibration: mean no-load reading of a texel", "the simulated pads' nominal", low=0,
              optional=True),
    ParamSpec("pad_threshold_counts", "pad_threshold_counts", "float", 1.0, "counts",
              "hand calibration: counts below this read 0", "the simulated pads' nominal", low=0, optional=True),
)
#: the SI fields of the hand calibration in :class:`~tactile_cli.controller.params.ControllerParams`
CALIBRATION_FIELDS = tuple(s.field for s in CALIBRATION_SPECS)


def calibration_of(values: dict, fallback: HandCalibration = UNCALIBRATED) -> HandCalibration:
    """The :class:`HandCalibration` of SI field values (:data:`CALIBRATION_FIELDS`; None or
    absent: ``fallback``'s)."""
    def get(name, default):
        v = values.get(name)
        return default if v is None else v

    r, s = fallback.response, fallback.statics
    return HandCalibration(
        tuple(float(v) for v in get("joint_stiffness_nm_per_rad", fallback.joint_stiffness_nm_per_rad)),
        PadResponse(float(get("pad_lag_slow_s", r.t1_s)), float(get("pad_lag_fast_s", r.t2_s)),
                    float(get("pad_creep_rate_per_s", r.creep_rate_per_s)),
                    float(get("pad_creep_time_s", r.creep_time_s))),
        PadStatics(float(get("pad_spread_m", s.spread_m)), float(get("pad_dead_zone_pa", s.dead_zone_pa)),
                   float(get("pad_gain_counts_per_pa", s.gain_counts_per_pa)),
                   float(get("pad_offset_counts", s.offset_counts)),
                   float(get("pad_threshold_counts", s.threshold_counts))))


def calibration_values(cal: HandCalibration) -> dict:
    """The SI field values of a :class:`HandCalibration` (the inverse of :func:`calibration_of`)."""
    r, s = cal.response, cal.statics
    return {"joint_stiffness_nm_per_rad": tuple(cal.joint_stiffness_nm_per_rad), "pad_lag_slow_s": r.t1_s,
            "pad_lag_fast_s": r.t2_s, "pad_creep_rate_per_s": r.creep_rate_per_s, "pad_creep_time_s": r.creep_time_s,
            "pad_spread_m": s.spread_m, "pad_dead_zone_pa": s.dead_zone_pa,
            "pad_gain_counts_per_pa": s.gain_counts_per_pa, "pad_offset_counts": s.offset_counts,
            "pad_threshold_counts": s.threshold_counts}


__all__ = ["CALIBRATION_FIELDS", "CALIBRATION_SPECS", "HandCalibration", "PadResponse", "PadStatics",
           "UNCALIBRATED", "calibration_of", "calibration_values"]


def _check_fields_match() -> None:  # the specs name every field of the flat form, and only them
    names = set(calibration_values(UNCALIBRATED))
    assert names == set(CALIBRATION_FIELDS), names ^ set(CALIBRATION_FIELDS)
    assert {f.name for f in fields(HandCalibration)} == {"joint_stiffness_nm_per_rad", "response", "statics"}


_check_fields_match()
