"""Parameter sets: the controller's (Algorithm 1) with the paper's defaults, validated.

Everything is stored in SI units and radians. The paper's units (mm, degrees) appear only
in the :class:`ParamSpec` tables (:data:`CONTROLLER_SPECS` here, the plant's and the
sensor's in :mod:`tactile_cli.plant`), the one place where the command line, config files,
grids and reports are converted.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import cached_property

from ..errors import ParameterError
from ..specs import ParamSpec, apply_specs, check_fields
from ..estimation.calibration import (CALIBRATION_FIELDS, CALIBRATION_SPECS, UNCALIBRATED, HandCalibration,
                                      calibration_of)
from ..estimation.fits import FIT_METHODS, UsabilityRule

ESTIMATORS = ("rolling", "paper")
LINE_DIRECTIONS = ("incremental", "absolute")


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of Algorithm 1 (Section IV defaults) and the tolerances E9 needs.

    Attributes
    ----------
    force_target_n : float
        F_d, desired grasp force (N). Paper: 4 N.
    mu : float
        Friction coefficient the controller assumes for the friction-cone test. Paper: 0.4.
    lambda_m_per_n : float
        lambda of Eq. (14), distance gain (m/N). Paper: 0.25 mm/N.
    dgamma_rad : float
        Delta-gamma of Eq. (8), orientation step (rad). Paper: 0.25 deg.
    window : int
        m: iterations before stage 2, and size of the sliding window of mapped points (E7).
    orientation_tol_rad : float
        E9: "orientation reached" when abs(eps_o) <= this (rad).
    no_improvement_iterations : int
        E9: stop when abs(eps_o) has not decreased for this many iterations.
    estimator : str
        E1: ``"rolling"`` (rigid-body rolling kinematics from joints and tactile contact
        points, the default) or ``"paper"`` (Eq. 2 with its parentheses restored).
    joint_stiffness_nm_per_rad : tuple of float or None
        Hand calibration: stiffness of the (proximal, distal) joints between encoder and
        link, used to estimate the deflected link angles for the rolling estimator and the
        object-frame mapping (:func:`tactile_cli.model.hand.deflected_joints`). ``inf`` disables
        the compensation. None: the hand's nominal (a run resolves it from its plant; outside
        one, :data:`~tactile_cli.estimation.calibration.UNCALIBRATED`'s).
    pad_lag_slow_s ... pad_threshold_counts : float or None
        Hand calibration of the pads (:mod:`tactile_cli.estimation.calibration`), used by the
        ``pad`` estimate; None: the hand's nominal, as for the joints. :attr:`calibration`
        is all of it as one value.
    roller_radius_m : float
        R of Eq. (2) (the fingertip radius the roller approximation assumes), m.
    line_direction : str
        Direction of the target contact line: ``"incremental"`` turns the measured line by
        the step of Eq. (8), ``theta_k + (gamma_{k+1} - gamma_k)`` (the default), or
        ``"absolute"``: E3 as written, ``theta_0 + gamma_{k+1}``, which assumes the contact
        line turns with the object; on rolling fingertips it does not, and the commanded
        turn then grows every iteration (see the README).
    fit_method : str or None
        Curvature estimate used in stage 2: ``"pad"`` (the rolling estimate with the pads'
        response and static map undone, :mod:`tactile_cli.estimation.padrolling`),
        ``"rolling"`` (rate of turn of the contact
        normal per rolled arc length, :func:`tactile_cli.rolling.fit_normal_rate`),
        ``"tangent"`` (circle tangent to the pad at the
        current contact, one unknown), ``"geometric"`` (free regression, Hyper then
        orthogonal refinement) or ``"hyper"`` (free algebraic fit only). None: the one that
        measures best on the hand (a run resolves it from its plant: ``pad`` on ``sdh2``,
        ``rolling`` on ``ideal``; outside one, :attr:`method` is ``rolling``).
    pad_window : int
        Readings the online ``pad`` estimate fits its slope over (the controller's).
    pad_kernel_m : float
        Half-width (m) of the offline ``pad`` estimate's kernel in the pad coordinate.
    max_gap_s : float
        Readings further apart than this (s) are a contact gap: the windows of mapped points
        and normal angles and the ``pad`` estimate restart.
    contact_threshold_n : float
        A pad whose summed force is below this reports "no contact" (N).
    min_fit_radius_m, max_fit_radius_m : float
        A fitted radius outside this range is unusable (stage 2 falls back to the virtual
        circumference for that finger). Near-flat surfaces exceed ``max_fit_radius_m``.
    max_fit_rms_m : float
        A fit whose residual RMS exceeds this is unusable.
    max_curvature_rel_std : float
        A fit whose curvature uncertainty exceeds this fraction of its curvature is unusable.
    """

    force_target_n: float = 4.0
    mu: float = 0.4
    lambda_m_per_n: float = 0.25e-3
    dgamma_rad: float = math.radians(0.25)
    window: int = 30
    orientation_tol_rad: float = math.radians(0.05)
    no_improvement_iterations: int = 20
    estimator: str = "rolling"
    roller_radius_m: float = 0.0627
    joint_stiffness_nm_per_rad: tuple | None = None
    line_direction: str = "incremental"
    fit_method: str | None = None
    contact_threshold_n: float = 0.2
    min_fit_radius_m: float = 0.002
    max_fit_radius_m: float = 0.25
    max_fit_rms_m: float = 0.5e-3
    max_curvature_rel_std: float = 0.5
    pad_window: int = 60
    pad_kernel_m: float = 0.7e-3
    max_gap_s: float = 0.3
    pad_lag_slow_s: float | None = None
    pad_lag_fast_s: float | None = None
    pad_creep_rate_per_s: float | None = None
    pad_creep_time_s: float | None = None
    pad_spread_m: float | None = None
    pad_dead_zone_pa: float | None = None
    pad_gain_counts_per_pa: float | None = None
    pad_offset_counts: float | None = None
    pad_threshold_counts: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, CONTROLLER_SPECS)
        if self.min_fit_radius_m >= self.max_fit_radius_m:
            raise ParameterError("min_fit_radius_m must be smaller than max_fit_radius_m "
                                                      f"({self.max_fit_radius_m * 1e3:g} mm), got "
                                                      f"{self.min_fit_radius_m * 1e3:.12g} mm",
                                 field="min_fit_radius_mm")

    @cached_property
    def usability(self) -> UsabilityRule:
        """The rule that decides whether a fitted radius is used in stage 2 (E8); made once
        (the parameters are frozen)."""
        return UsabilityRule(self.min_fit_radius_m, self.max_fit_radius_m, self.max_fit_rms_m,
                             self.max_curvature_rel_std)

    @property
    def method(self) -> str:
        """The curvature estimate of stage 2: :attr:`fit_method`, ``rolling`` when not set."""
        return self.fit_method or "rolling"

    @cached_property
    def calibration(self) -> HandCalibration:
        """The hand calibration (:class:`~tactile_cli.estimation.calibration.HandCalibration`);
        a value not set is :data:`~tactile_cli.estimation.calibration.UNCALIBRATED`'s."""
        return calibration_of({f: getattr(self, f) for f in CALIBRATION_FIELDS}, UNCALIBRATED)

    @cached_property
    def stiffness(self) -> tuple[float, float]:
        """The joints' stiffness the compliance compensation uses (N m/rad)."""
        return self.calibration.joint_stiffness_nm_per_rad

    def unresolved(self) -> tuple[str, ...]:
        """The fields left to the hand's nominal (None)."""
        return tuple(f for f in (*CALIBRATION_FIELDS, "fit_method") if getattr(self, f) is None)

    def resolved(self, calibration: HandCalibration, method: str) -> "ControllerParams":
        """These parameters with every field left unset (None) taken from a hand's nominal
        ``calibration`` and its best ``method``; the ones set stay."""
        from dataclasses import replace as _replace

        from ..estimation.calibration import calibration_values

        nominal = calibration_values(calibration)
        changes = {f: nominal[f] for f in CALIBRATION_FIELDS if getattr(self, f) is None}
        if self.fit_method is None:
            changes["fit_method"] = method
        return _replace(self, **changes) if changes else self

    @classmethod
    def from_paper_units(cls, base: "ControllerParams | None" = None, **values) -> "ControllerParams":
        """Build from values in the paper's units (keys of :data:`CONTROLLER_SPECS`)."""
        return apply_specs(base or cls(), CONTROLLER_SPECS, values)

    def to_paper_units(self) -> dict:
        """The parameters in the paper's units (for reports and recordings)."""
        return {spec.key: spec.to_paper(getattr(self, spec.field)) for spec in CONTROLLER_SPECS}

    def as_dict(self) -> dict:
        """SI values keyed by field name."""
        return asdict(self)


_DEG = math.pi / 180.0
#: the controller's parameters in paper units (the command line's, the config files', the grids')
CONTROLLER_SPECS = (
    ParamSpec("force_n", "force_target_n", "float", 1.0, "N", "F_d, desired grasp force", "paper, Section IV: 4 N",
              above=0, label="force_target_n (F_d)"),
    ParamSpec("mu", "mu", "float", 1.0, "", "friction coefficient assumed by the friction-cone test",
              "paper, Section IV: 0.4", above=0),
    ParamSpec("lambda_mm_per_n", "lambda_m_per_n", "float", 1e-3, "mm/N", "lambda of Eq. (14)",
              "paper, Section IV: 0.25 mm/N", above=0, label="lambda_m_per_n (lambda)"),
    ParamSpec("dgamma_deg", "dgamma_rad", "float", _DEG, "deg", "Delta-gamma of Eq. (8)",
              "paper, Section IV: 0.25 deg", above=0, high=10, label="dgamma_rad (dgamma)"),
    ParamSpec("window", "window", "int", 1, "iterations",
              "m: iterations before local curvatures, and fit window (E7)", "paper, Section IV: 30", low=3,
              label="window (m)"),
    ParamSpec("tolerance_deg", "orientation_tol_rad", "float", _DEG, "deg",
              "orientation reached when abs(eps_o) <= this (E9)", "project choice (E9)", above=0,
              label="orientation_tol_rad (orientation tolerance)"),
    ParamSpec("patience", "no_improvement_iterations", "int", 1, "iterations",
              "stop after this many iterations without improvement (E9)", "project choice (E9)", low=1,
              label="no_improvement_iterations"),
    ParamSpec("estimator", "estimator", "str", None, "", "orientation estimator (E1)", "project choice (E1)",
              ESTIMATORS),
    ParamSpec("roller_radius_mm", "roller_radius_m", "float", 1e-3, "mm", "R of Eq. (2)",
              "the SDH2 distal pad arc radius (public mesh, README \"The model\")", above=0,
              label="roller_radius_m (roller radius R)"),
    ParamSpec("fit_method", "fit_method", "str", None, "", "local-curvature estimate used in stage 2 (E8)",
              "project choice (E8): the one that measures best on the hand (pad on sdh2, rolling on ideal)",
              FIT_METHODS, optional=True),
    ParamSpec("line_direction", "line_direction", "str", None, "", "target contact-line direction (E11)",
              "project choice (E11)", LINE_DIRECTIONS),
    ParamSpec("contact_threshold_n", "contact_threshold_n", "float", 1.0, "N",
              "a pad reads no contact below this summed force", "project choice", above=0,
              label="contact_threshold_n (contact threshold)"),
    ParamSpec("min_fit_radius_mm", "min_fit_radius_m", "float", 1e-3, "mm", "smallest usable fitted radius (E8)",
              "project choice", above=0, label="min_fit_radius_m (minimum fit radius)"),
    ParamSpec("max_fit_radius_mm", "max_fit_radius_m", "float", 1e-3, "mm", "largest usable fitted radius (E8)",
              "project choice", above=0, label="max_fit_radius_m (maximum fit radius)"),
    ParamSpec("max_fit_rms_mm", "max_fit_rms_m", "float", 1e-3, "mm", "largest usable fit residual (E8)",
              "project choice", above=0, label="max_fit_rms_m (maximum fit RMS)"),
    ParamSpec("max_curvature_rel_std", "max_curvature_rel_std", "float", 1.0, "",
              "largest usable relative curvature uncertainty (E8)", "project choice", above=0,
              label="max_curvature_rel_std (maximum relative curvature uncertainty)"),
    ParamSpec("pad_window", "pad_window", "int", 1, "iterations",
              "readings the online pad-model curvature fits its slope over", "project choice (measured: 60 beats 30 "
              "and 45 on the sdh2 twin)", low=5),
    ParamSpec("pad_kernel_mm", "pad_kernel_m", "float", 1e-3, "mm",
              "half-width of the offline pad-model curvature's kernel in the pad coordinate",
              "project choice (a fifth of the texel pitch)", above=0, high=20),
    ParamSpec("max_gap_s", "max_gap_s", "float", 1.0, "s", "readings further apart are a contact gap: the curvature "
              "windows restart", "project choice (four iterations of the SDH2, one and a half of its driver's joint "
              "states)", above=0),
    *CALIBRATION_SPECS,
)

