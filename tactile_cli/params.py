"""Controller parameters (Algorithm 1) with the paper's defaults, validated on construction.

Everything is stored in SI units and radians. The paper's units (mm, degrees) appear only
in :meth:`ControllerParams.from_paper_units` and :meth:`ControllerParams.to_paper_units`,
the one place where the command line and config files are converted.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

ESTIMATORS = ("rolling", "paper")
LINE_DIRECTIONS = ("incremental", "absolute")
FIT_METHODS = ("rolling", "tangent", "geometric", "hyper")


class ParameterError(ValueError):
    """A parameter value is out of its valid range; the message names it."""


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
    joint_stiffness_nm_per_rad : tuple of float
        Hand calibration: stiffness of the (proximal, distal) joints between encoder and
        link, used to estimate the deflected link angles for the rolling estimator and the
        object-frame mapping (:func:`tactile_cli.hand.deflected_joints`). ``inf`` disables
        the compensation.
    roller_radius_m : float
        R of Eq. (2) (the fingertip radius the roller approximation assumes), m.
    line_direction : str
        Direction of the target contact line: ``"incremental"`` turns the measured line by
        the step of Eq. (8), ``theta_k + (gamma_{k+1} - gamma_k)`` (the default), or
        ``"absolute"``: E3 as written, ``theta_0 + gamma_{k+1}``, which assumes the contact
        line turns with the object; on rolling fingertips it does not, and the commanded
        turn then grows every iteration (see the README).
    fit_method : str
        Curvature estimate used in stage 2: ``"rolling"`` (rate of turn of the contact
        normal per rolled arc length, :func:`tactile_cli.rolling.fit_normal_rate`),
        ``"tangent"`` (circle tangent to the pad at the
        current contact, one unknown), ``"geometric"`` (free regression, Hyper then
        orthogonal refinement) or ``"hyper"`` (free algebraic fit only).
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
    joint_stiffness_nm_per_rad: tuple = (40.0, 8.0)
    line_direction: str = "incremental"
    fit_method: str = "rolling"
    contact_threshold_n: float = 0.2
    min_fit_radius_m: float = 0.002
    max_fit_radius_m: float = 0.25
    max_fit_rms_m: float = 0.5e-3
    max_curvature_rel_std: float = 0.5

    def __post_init__(self) -> None:
        positive = (
            ("force_target_n", "F_d"),
            ("mu", "mu"),
            ("lambda_m_per_n", "lambda"),
            ("dgamma_rad", "dgamma"),
            ("orientation_tol_rad", "orientation tolerance"),
            ("roller_radius_m", "roller radius R"),
            ("contact_threshold_n", "contact threshold"),
            ("min_fit_radius_m", "minimum fit radius"),
            ("max_fit_radius_m", "maximum fit radius"),
            ("max_fit_rms_m", "maximum fit RMS"),
            ("max_curvature_rel_std", "maximum relative curvature uncertainty"),
        )
        for name, label in positive:
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ParameterError(f"{name} ({label}) must be a finite number > 0, got {value!r}")
        stiff = self.joint_stiffness_nm_per_rad
        if len(stiff) != 2 or not all(isinstance(v, (int, float)) and v > 0 for v in stiff):
            raise ParameterError(f"joint_stiffness_nm_per_rad must be two numbers > 0 (inf allowed), got {stiff!r}")
        if not isinstance(self.window, int) or self.window < 3:
            raise ParameterError(f"window (m) must be an integer >= 3, got {self.window!r}")
        if not isinstance(self.no_improvement_iterations, int) or self.no_improvement_iterations < 1:
            raise ParameterError(
                f"no_improvement_iterations must be an integer >= 1, got {self.no_improvement_iterations!r}"
            )
        if self.dgamma_rad > math.radians(10):
            raise ParameterError(f"dgamma_rad must be at most 10 deg, got {math.degrees(self.dgamma_rad):g} deg")
        if self.estimator not in ESTIMATORS:
            raise ParameterError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {self.estimator!r}")
        if self.line_direction not in LINE_DIRECTIONS:
            raise ParameterError(
                f"line_direction must be one of {', '.join(LINE_DIRECTIONS)}, got {self.line_direction!r}"
            )
        if self.fit_method not in FIT_METHODS:
            raise ParameterError(f"fit_method must be one of {', '.join(FIT_METHODS)}, got {self.fit_method!r}")
        if self.min_fit_radius_m >= self.max_fit_radius_m:
            raise ParameterError("min_fit_radius_m must be smaller than max_fit_radius_m")

    # --- the one place where the paper's units are converted -----------------------------
    #: paper-unit name -> (SI field, factor from paper unit to SI)
    PAPER_UNITS = {
        "force_n": ("force_target_n", 1.0),
        "mu": ("mu", 1.0),
        "lambda_mm_per_n": ("lambda_m_per_n", 1e-3),
        "dgamma_deg": ("dgamma_rad", math.pi / 180.0),
        "window": ("window", 1),
        "tolerance_deg": ("orientation_tol_rad", math.pi / 180.0),
        "patience": ("no_improvement_iterations", 1),
        "estimator": ("estimator", None),
        "roller_radius_mm": ("roller_radius_m", 1e-3),
        "fit_method": ("fit_method", None),
        "line_direction": ("line_direction", None),
        "contact_threshold_n": ("contact_threshold_n", 1.0),
        "min_fit_radius_mm": ("min_fit_radius_m", 1e-3),
        "max_fit_radius_mm": ("max_fit_radius_m", 1e-3),
        "max_fit_rms_mm": ("max_fit_rms_m", 1e-3),
        "max_curvature_rel_std": ("max_curvature_rel_std", 1.0),
    }

    @classmethod
    def from_paper_units(cls, base: "ControllerParams | None" = None, **values) -> "ControllerParams":
        """Build from values in the paper's units (mm, deg); unknown keys are an error."""
        base = base or cls()
        changes = {}
        for key, value in values.items():
            if value is None:
                continue
            if key not in cls.PAPER_UNITS:
                raise ParameterError(f"unknown controller parameter {key!r}")
            name, factor = cls.PAPER_UNITS[key]
            if factor == 1 and name in ("window", "no_improvement_iterations"):
                if isinstance(value, float) and not value.is_integer():
                    raise ParameterError(f"{key} must be an integer, got {value!r}")
                changes[name] = int(value)
            elif factor is None:
                changes[name] = str(value)
            else:
                try:
                    changes[name] = float(value) * factor
                except (TypeError, ValueError):
                    raise ParameterError(f"{key} must be a number, got {value!r}") from None
        return replace(base, **changes)

    def to_paper_units(self) -> dict:
        """The parameters in the paper's units (for reports and recordings)."""
        out = {}
        for key, (name, factor) in self.PAPER_UNITS.items():
            value = getattr(self, name)
            out[key] = value if factor in (None, 1) else value / factor
        return out

    def as_dict(self) -> dict:
        """SI values keyed by field name."""
        return asdict(self)


def field_names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(ControllerParams))
