"""Algorithm 1 (Montaño & Suárez) as a pure step function.

``step(state, measurement, target, params, hand, pad) -> (state, Command)`` computes one
iteration k from the joint angles and the two tactile frames only; it never sees the
simulator. Equation numbers are the paper's; E1-E11 are the project's corrections listed in
the README ("Differences from the paper"). The perception half (contacts, gamma_k, the
object-frame mapping, the controller's memory) is :mod:`tactile_cli.controller.perception`; this module
decides (targets, stage 2, IK, termination). Like the perception, it computes on floats and
makes arrays only for the :class:`Command` and its record.

Frames: W and O as in :mod:`tactile_cli.model.records`. SI units and radians throughout.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from ..estimation.circle import CircleFit
from ..estimation.fits import FingerEstimate, estimate_curvature_pair, usable_radius
from ..estimation.padrolling import interval, pad_estimates
from ..estimation.rolling import gamma_rolling_increment
from ..model.geometry import NAN2, dot2
from ..model.hand import HandGeometry, contact_w_at, hand_ik_at, profile_point
from ..model.outcomes import Stop, Termination
from ..model.pad import PadLayout, pad_contact
from .params import ControllerParams
from .perception import ControllerState, InitialGrasp, Observation, contact_lost, gamma_paper, observe, perceive
from ..model.records import FingerFit, Measurement, StepRecord


@dataclass(frozen=True)
class Target:
    """One protocol segment: desired orientation gamma_d and whether stage 2 is allowed.

    ``max_iterations`` (None: no limit) truncates the segment: its last iteration ends with
    :attr:`Termination.ITERATION_LIMIT` (a truncation, not one of Algorithm 1's conditions).
    """

    gamma_rad: float
    use_curvatures: bool
    segment: int = 0
    max_iterations: int | None = None


@dataclass(frozen=True)
class Command:
    """What the controller asks of the hand: move to ``q_target_rad`` unless ``stop`` is set."""

    q_target_rad: np.ndarray
    stop: Stop | None
    record: StepRecord

    @property
    def terminated(self) -> bool:
        return self.stop is not None


def distance_step(params: ControllerParams, eps_f: float) -> float:
    """Eq. (14) with E5: Delta d for the force error eps_f = F_k - F_d."""
    lam = params.lambda_m_per_n
    if eps_f > 0:
        return lam * eps_f
    return 2.0 * lam * (eps_f - eps_f * eps_f)  # E5: printed "+ eps_f^2" would open the fingers for eps_f < -1 N


def next_gamma(params: ControllerParams, gamma: float, eps_o: float) -> float:
    """Eq. (8) with E4: eps_o enters tanh in degrees."""
    return gamma + math.tanh(math.degrees(eps_o)) * params.dgamma_rad


@functools.lru_cache(maxsize=64)
def _no_fit(reason: str) -> FingerFit:
    """The record of a finger without a fit (immutable: NAN2 is read-only, so one per reason)."""
    return FingerFit(False, False, reason, math.nan, math.nan, NAN2, NAN2, math.nan, math.nan, math.nan, 0)


def _finger_fit_record(est: FingerEstimate | None, used: bool, reason: str, center_w,
                       oracle: bool = False) -> FingerFit:
    if est is None:
        return replace(_no_fit(reason), oracle=True) if oracle else _no_fit(reason)
    fit = est.fit
    low, high = interval(fit)
    return FingerFit(
        bool(fit.ok), used, reason, float(fit.radius_m) if fit.ok else math.nan,
        float(fit.curvature_per_m) if fit.ok else math.nan,
        _center(fit) if fit.ok else NAN2,
        np.asarray(center_w, dtype=float), float(fit.rms_m), float(fit.curvature_std_per_m),
        float(fit.arc_span_rad), int(fit.n_points), low, high, oracle,
    )

def _center(fit) -> np.ndarray:
    """``fit.center_m`` (anchor + normal / curvature, NaN for a line) computed on floats: the
    same two divisions and additions as numpy's on the (2,) arrays, without their call costs."""
    k = fit.curvature_per_m
    if k == 0.0:
        return np.array([math.nan, math.nan])
    (ax, ay), (nx, ny) = np.asarray(fit.anchor_m, dtype=float).tolist(), np.asarray(fit.normal, dtype=float).tolist()
    return np.array((ax + nx / k, ay + ny / k))


def normals_o(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """The inward pad normals of both contacts in O."""
    (n1x, n1y), (n2x, n2y) = obs.normal_w.tolist()
    c, s = math.cos(-obs.gamma_rad), math.sin(-obs.gamma_rad)  # geometry.rotate(-gamma, n) of each, on floats
    return np.array((c * n1x - s * n1y, s * n1x + c * n1y)), np.array((c * n2x - s * n2y, s * n2x + c * n2y))


def fit_fingers(obs: Observation, params: ControllerParams, method: str | None = None) -> tuple[FingerEstimate, ...]:
    """Each finger's curvature estimate over its window (E7, E8) and whether it is usable.

    ``pad`` reads the observation's pad-model memory (kept when it is the controller's method)."""
    normals = normals_o(obs)
    method = method or params.method
    if method == "pad":
        fits = pad_estimates(obs.pad, obs.p_mapped_o, normals)
        return tuple(usable_radius(fits[i], params.usability, normals[i], obs.p_mapped_o[i]) for i in range(2))
    return estimate_curvature_pair(method, obs.windows, obs.normal_windows, obs.p_mapped_o, normals,
                                   params.usability)


def oracle_estimate(curvature_per_m: float, obs: Observation, finger: int, params: ControllerParams) -> FingerEstimate:
    """The estimate of a given (true) curvature at a finger's contact, under the controller's
    usability rule (a radius out of its range, a flat face, falls back as an estimate would)."""
    normal = normals_o(obs)[finger]
    k = float(curvature_per_m)
    fit = CircleFit(True, "", "oracle", k, np.array(obs.p_mapped_o[finger], dtype=float), normal, 0.0, 0.0, 0.0, 0)
    return usable_radius(fit, params.usability, normal, obs.p_mapped_o[finger])


def step(
    state: ControllerState,
    meas: Measurement,
    target: Target,
    params: ControllerParams,
    hand: HandGeometry,
    pad: PadLayout,
    oracle_curvature: tuple[float | None, float | None] | None = None,
) -> tuple[ControllerState, Command]:
    """One iteration of Algorithm 1 (lines 3-16). Never raises on bad geometry.

    ``oracle_curvature``: per finger, a curvature (1/m) to use in stage 2 in place of the
    estimate (None for a finger: its estimate), e.g. the simulation's truth at the contact
    for the oracle ablation; its circle is recorded with ``oracle`` set. A curvature that is
    not a number (the oracle had no true contact for that finger) is not replaced by the
    estimate: that finger takes the virtual circumference, recorded as the oracle's.
    """
    if target.segment != state.segment:  # a new call of Algorithm 1: E9 counters restart
        state = replace(state, segment=target.segment, segment_iterations=0, best_abs_eps=math.inf, since_best=0)
    k = state.k
    perceived = perceive(state, meas, params, hand, pad)  # observe(), its new state made once, below
    if isinstance(perceived, Stop):
        lost = contact_lost(state) if perceived.termination is Termination.CONTACT_LOST else state
        return lost, _stop(state, meas, target, perceived, params, pad)
    obs, memory = perceived
    notes: list[str] = []
    if obs.restart:
        notes.append(obs.restart)
    if obs.mapping_flagged:
        notes.append(f"mapping: circles do not meet (residual {obs.mapping_residual_m * 1e3:.3f} mm)")
    (p1x, p1y), (p2x, p2y) = p = obs.p_w.tolist()
    n = obs.normal_w.tolist()
    d, gamma = obs.d_m, obs.gamma_rad
    force = obs.force_n
    eps_o = target.gamma_rad - gamma  # Eq. (3)

    # Eq. (8) with E4; the direction of the target contact line (E3, and E11 of the README)
    gamma_next = next_gamma(params, gamma, eps_o)
    if params.line_direction == "absolute":
        theta_next = obs.initial.theta_rad + gamma_next  # E3 as written
    else:
        theta_next = obs.theta_rad + (gamma_next - gamma)  # E11: turn the measured line by the step
    ux, uy = math.cos(theta_next), math.sin(theta_next)
    mid_x, mid_y = 0.5 * (p1x + p2x), 0.5 * (p1y + p2y)
    sign = (-1.0, 1.0)
    half = [sign[i] * (d / 2) for i in range(2)]
    p_star = [[mid_x + half[i] * ux, mid_y + half[i] * uy] for i in range(2)]  # Eq. (4)-(7) (E2)

    # stage 2: local curvatures, Eq. (9)-(12) (E2), per finger with fallback (E8)
    fits: list[FingerFit] = []
    stage = 0
    if target.use_curvatures and k > params.window:
        for i, est in enumerate(fit_fingers(obs, params)):
            given = oracle_curvature[i] if oracle_curvature is not None else None
            oracle = given is not None
            if oracle and given != given:
                notes.append(f"finger {i + 1}: no true contact for the oracle, virtual circumference")
                fits.append(_finger_fit_record(None, False, "oracle: no true contact", NAN2, True))
                continue
            if oracle:
                est = oracle_estimate(given, obs, i, params)
            r = est.radius_m
            if r is None:
                notes.append(f"finger {i + 1}: {'oracle curvature' if oracle else 'fit'} unusable ({est.why}), "
                             "virtual circumference")
                fits.append(_finger_fit_record(est, False, est.why, NAN2, oracle))
                continue
            (px, py), (nx, ny) = p[i], n[i]
            cx, cy = px + r * nx, py + r * ny  # centre at distance r along the inward normal
            if params.line_direction == "absolute":
                p_star[i] = [cx + sign[i] * r * ux, cy + sign[i] * r * uy]  # Eq. (9)-(12) with E3 as written
            else:  # E11: turn the contact about the centre of its circle by the step
                c, sn = math.cos(gamma_next - gamma), math.sin(gamma_next - gamma)
                p_star[i] = [cx - r * (c * nx - sn * ny), cy - r * (sn * nx + c * ny)]
            fits.append(_finger_fit_record(est, True, "oracle" if oracle else "", (cx, cy), oracle))
            stage = 1
    else:
        why = "stage 1" if target.use_curvatures else "curvatures off"
        fits = [_finger_fit_record(None, False, why, NAN2)] * 2

    # Eq. (13)-(14) with E5, Eq. (15)
    eps_f = force - params.force_target_n
    d_next = d + distance_step(params, eps_f)
    (s1x, s1y), (s2x, s2y) = p_star
    rx, ry = 0.5 * (s1x + s2x), 0.5 * (s1y + s2y)
    p_target = []
    degenerate = False
    for i in range(2):
        dx, dy = p_star[i][0] - rx, p_star[i][1] - ry
        norm = math.hypot(dx, dy)
        if not (norm > 1e-9 and math.isfinite(norm)):
            degenerate = True
            dx, dy, norm = sign[i] * ux, sign[i] * uy, 1.0
        p_target.append((rx + (d_next / 2) * dx / norm, ry + (d_next / 2) * dy / norm))

    # line 15: IK of the pad points in contact now
    s1, s2 = memory[4]  # obs.s_m as floats
    local1, local2 = profile_point(hand, s1), profile_point(hand, s2)  # the contacts' pad points (IK, friction)
    (t1x, t1y), (t2x, t2y) = p_target
    q_target, reachable, ik_reason = hand_ik_at(hand, t1x, t1y, t2x, t2y, local1, local2,
                                                np.asarray(meas.joints_rad, dtype=float).tolist())

    # line 16: the four termination conditions (E9), in a fixed order
    abs_eps = abs(eps_o)
    best, since = state.best_abs_eps, state.since_best
    if abs_eps < best - 1e-12:
        best, since = abs_eps, 0
    else:
        since += 1
    seg_iterations = state.segment_iterations + 1
    stop = None
    if degenerate:
        stop = Stop(Termination.DEGENERATE, "target contact points coincide")
    elif abs_eps <= params.orientation_tol_rad:
        stop = Stop(Termination.REACHED)
    elif since >= params.no_improvement_iterations:
        stop = Stop(Termination.NO_IMPROVEMENT, f"for {since} iterations")
    elif not reachable:
        stop = Stop(Termination.WORKSPACE, ik_reason)
    else:
        friction_ok, friction_why = _friction_at(hand, q_target, local1, local2, params.mu)
        if not friction_ok:
            stop = Stop(Termination.FRICTION, friction_why)
    if stop is None and target.max_iterations is not None and seg_iterations >= target.max_iterations:
        stop = Stop(Termination.ITERATION_LIMIT)  # a truncation, not one of Algorithm 1's conditions

    q_target = np.array(q_target)
    record = StepRecord(
        stamp_ns=meas.stamp_ns, segment=target.segment, iteration=k, use_curvatures=target.use_curvatures,
        stage=stage, force_n=force, finger_force_n=obs.finger_force_n, gamma_rad=gamma,
        gamma_paper_rad=obs.gamma_paper_rad, gamma_target_rad=target.gamma_rad, gamma_next_rad=gamma_next,
        eps_o_rad=eps_o, d_m=d, d_next_m=d_next, theta_rad=obs.theta_rad, s_m=obs.s_m, p_contact_w=obs.p_w,
        normal_w=obs.normal_w, p_star_w=np.array(p_star), p_target_w=np.array(p_target), q_target_rad=q_target,
        reachable=reachable, p_mapped_o=obs.p_mapped_o, mapping_flagged=obs.mapping_flagged, fits=(fits[0], fits[1]),
        termination=stop, note="; ".join(notes),
    )
    state = ControllerState(*memory, segment=state.segment, segment_iterations=seg_iterations, best_abs_eps=best,
                            since_best=since)
    return state, Command(q_target, stop, record)


def _apart(a: float, b: float) -> tuple[str, str]:
    """``a`` and ``b`` (a > b) with the fewest decimals (1 to 6) that tell them apart."""
    for digits in range(1, 7):
        ta, tb = f"{a:.{digits}f}", f"{b:.{digits}f}"
        if ta != tb:
            return ta, tb
    return f"{a:.6g}", f"{b:.6g}"


def friction_check(hand: HandGeometry, q_target, s, mu: float) -> tuple[bool, str]:
    """Friction cone at the target contacts: angle(contact line, pad normal) <= atan(mu)."""
    s1, s2 = np.asarray(s, dtype=float).tolist()
    return _friction_floats(hand, np.asarray(q_target, dtype=float).tolist(), s1, s2, mu)


def _friction_floats(hand: HandGeometry, q, s1: float, s2: float, mu: float) -> tuple[bool, str]:
    """:func:`friction_check` on floats: joints (4,), pad coordinates of f1 and f2."""
    return _friction_at(hand, q, profile_point(hand, s1), profile_point(hand, s2), mu)


def _friction_at(hand: HandGeometry, q, local1, local2, mu: float) -> tuple[bool, str]:
    """:func:`_friction_floats` of the contacts' pad points (``profile_point`` of s1 and s2)."""
    p1x, p1y, n1x, n1y = contact_w_at(hand, 0, q[0], q[1], local1)
    p2x, p2y, n2x, n2y = contact_w_at(hand, 1, q[2], q[3], local2)
    lx, ly = p2x - p1x, p2y - p1y
    norm = math.hypot(lx, ly)
    if not norm > 0:
        return False, "target contacts coincide"
    ex, ey = lx / norm, ly / norm
    limit = math.atan(mu)
    for i, (nx, ny, dx, dy) in enumerate(((n1x, n1y, ex, ey), (n2x, n2y, -ex, -ey))):
        angle = math.acos(max(-1.0, min(1.0, dot2(nx, ny, dx, dy))))
        if angle > limit:
            a_text, l_text = _apart(math.degrees(angle), math.degrees(limit))
            return False, f"finger {i + 1} at {a_text} deg > atan(mu) = {l_text} deg"
    return True, ""


def _stop(state, meas, target, stop: Stop, params, pad) -> Command:
    """A terminating command for an iteration whose measurement cannot be used."""
    q = np.asarray(meas.joints_rad, dtype=float)
    c = [pad_contact(x, pad, params.contact_threshold_n) for x in (meas.texels1, meas.texels2)]
    forces = np.array([x.force_n for x in c])
    nan22 = np.full((2, 2), math.nan)
    none_fit = _finger_fit_record(None, False, stop.text, NAN2)
    record = StepRecord(
        stamp_ns=meas.stamp_ns, segment=target.segment, iteration=state.k, use_curvatures=target.use_curvatures,
        stage=0, force_n=float(forces.mean()), finger_force_n=forces, gamma_rad=state.gamma_rad,
        gamma_paper_rad=math.nan, gamma_target_rad=target.gamma_rad, gamma_next_rad=state.gamma_rad,
        eps_o_rad=target.gamma_rad - state.gamma_rad, d_m=math.nan, d_next_m=math.nan, theta_rad=math.nan,
        s_m=NAN2, p_contact_w=nan22, normal_w=nan22, p_star_w=nan22, p_target_w=nan22, q_target_rad=q,
        reachable=False, p_mapped_o=nan22, mapping_flagged=False, fits=(none_fit, none_fit),
        termination=stop, note=stop.text,
    )
    return Command(q, stop, record)

__all__ = [
    "Command", "ControllerState", "InitialGrasp", "Observation", "Target", "observe", "fit_fingers", "normals_o",
    "oracle_estimate", "step",
    "distance_step", "next_gamma", "gamma_paper", "gamma_rolling_increment", "friction_check",
]
