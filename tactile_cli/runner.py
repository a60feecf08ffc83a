"""The experiment: blind grasp, then the protocol of Section IV, plant <-> controller.

One loop owns the run: measure (joints + texels) -> controller step -> command the servos
-> let them move for the motion time -> next iteration, until each protocol segment's
termination condition; every measurement, step, truth sample and timing goes to the sink
(the recording). The controller never sees the plant; the runner reads the plant's truth
only to record it and to detect a dropped object or diverged physics.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from . import __version__
from .controller import ControllerState, Target, step
from .hand import HandGeometry, finger_ik, pad_point_w, pad_profile
from .objects import ObjectSpec
from .pad import PadLayout, SensorModel, pad_contact
from .params import ControllerParams
from .plant import Plant, PlantParams
from .records import RunStatus, StepRecord, TimingRecord

DROPPED = "object dropped"
DIVERGED = "physics diverged"
ITERATION_LIMIT = "iteration limit"
GRASP_FAILED = "grasp failed"


@dataclass(frozen=True)
class Segment:
    """One call of Algorithm 1: turn to ``gamma_rad`` with or without local curvatures."""

    gamma_rad: float
    use_curvatures: bool


#: Section IV: +5 and -5 deg with local curvatures, then +5 and 0 deg without them.
PAPER_PROTOCOL = (
    Segment(math.radians(5.0), True),
    Segment(math.radians(-5.0), True),
    Segment(math.radians(5.0), False),
    Segment(0.0, False),
)


def parse_protocol(text: str) -> tuple[Segment, ...]:
    """``"+5c,-5c,+5,0"``: angles in degrees, suffix ``c`` = with local curvatures."""
    segments = []
    for item in text.replace(" ", "").split(","):
        if not item:
            continue
        use = item.lower().endswith("c")
        number = item[:-1] if use else item
        try:
            angle = float(number)
        except ValueError:
            raise ValueError(f"--protocol item {item!r}: expected an angle in degrees, optionally with suffix c") from None
        if not (math.isfinite(angle) and abs(angle) <= 30.0):
            raise ValueError(f"--protocol angle {angle:g} deg is beyond what the fingers can turn (|angle| <= 30 deg)")
        segments.append(Segment(math.radians(angle), use))
    if not segments:
        raise ValueError("--protocol is empty")
    return tuple(segments)


def format_protocol(protocol) -> str:
    return ",".join(f"{math.degrees(s.gamma_rad):+g}{'c' if s.use_curvatures else ''}" for s in protocol)


@dataclass(frozen=True)
class GraspParams:
    """The blind grasp: where the object is brought, how the fingers close and squeeze."""

    contact_s_m: float = 0.020  # pad coordinate where the pads are meant to meet the object
    open_rad: float = math.radians(10.0)  # how far the proximal joints start opened
    close_speed_rad_s: float = math.radians(20.0)
    contact_force_n: float = 0.3
    jitter_xy_m: tuple[float, float] = (0.001, 0.002)
    jitter_angle_rad: float = math.radians(3.0)
    squeeze_force_n: float | None = None  # grasp force before iteration 0 (None: F_d)
    squeeze_tolerance_n: float = 0.15
    max_squeeze_steps: int = 80
    settle_s: float = 0.2


@dataclass(frozen=True)
class RunConfig:
    spec: ObjectSpec
    controller: ControllerParams = ControllerParams()
    plant: PlantParams = PlantParams()
    sensor: SensorModel = SensorModel()
    layout: PadLayout = PadLayout()
    hand: HandGeometry = HandGeometry()
    grasp: GraspParams = GraspParams()
    protocol: tuple[Segment, ...] = PAPER_PROTOCOL
    seed: int = 0
    max_iterations_per_segment: int = 400
    drop_distance_m: float = 0.015

    def to_metadata(self) -> dict[str, str]:
        meta = {
            "tool_version": __version__,
            "seed": str(self.seed),
            "protocol": format_protocol(self.protocol),
            "max_iterations_per_segment": str(self.max_iterations_per_segment),
            "drop_distance_mm": repr(self.drop_distance_m * 1e3),
        }
        meta.update({f"controller.{k}": repr(v) for k, v in self.controller.as_dict().items()})
        meta.update({f"paper.{k}": repr(v) for k, v in self.controller.to_paper_units().items()})
        meta.update({f"plant.{k}": v for k, v in self.plant.to_metadata().items()})
        meta.update({f"sensor.{k}": v for k, v in self.sensor.to_metadata().items()})
        meta.update({f"grasp.{k}": repr(v) for k, v in self.grasp.__dict__.items()})
        meta.update(self.spec.to_metadata())
        return meta


@dataclass(frozen=True)
class SegmentSummary:
    segment: int
    gamma_target_rad: float
    use_curvatures: bool
    iterations: int
    mean_force_n: float
    force_variance_n2: float
    gamma_estimated_rad: float
    gamma_true_rad: float
    termination: str


@dataclass(frozen=True)
class RunSummary:
    object: str
    seed: int
    complete: bool
    reason: str
    iterations: int
    segments: tuple[SegmentSummary, ...]
    sim_time_s: float
    wall_s: dict = field(default_factory=dict)
    physics_steps: int = 0


class NullSink:
    """A sink that records nothing (benchmarks, quick checks)."""

    def write_measurement(self, m):
        pass

    def write_step(self, s):
        pass

    def write_truth(self, t):
        pass

    def write_timing(self, t):
        pass


def grasp_pose(config: RunConfig, rng: np.random.Generator):
    """Open joints and object pose for the blind grasp (pose drawn from the seed)."""
    hand, g = config.hand, config.grasp
    _, n_local, _ = pad_profile(hand, g.contact_s_m)
    a0 = math.atan2(n_local[0], n_local[1])  # distal link angle that makes the pad normal horizontal
    centre_x = hand.base_distance_m / 2
    half = config.spec.width_m / 2
    # solve for the proximal angle that puts pad point s at x = centre - half (two passes)
    b = 0.0
    for _ in range(3):
        p, _ = pad_point_w(hand, 0, [b, a0 - b], g.contact_s_m)
        res = finger_ik(hand, 0, [centre_x - half, p[1]], g.contact_s_m, q_near=[b, a0 - b])
        if not res.reachable:
            raise ValueError(f"object {config.spec.name} ({config.spec.width_m * 1e3:.0f} mm wide) cannot be grasped")
        b = float(res.q_rad[0])
    p, _ = pad_point_w(hand, 0, [b, a0 - b], g.contact_s_m)
    jx, jy = g.jitter_xy_m
    pose = (
        centre_x + rng.uniform(-jx, jx),
        p[1] + rng.uniform(-jy, jy),
        rng.uniform(-g.jitter_angle_rad, g.jitter_angle_rad),
    )
    b_open = b - g.open_rad
    q_open = np.array([b_open, a0 - b_open, b_open, a0 - b_open])
    return q_open, pose, a0


def blind_grasp(plant: Plant, config: RunConfig, a0: float) -> str:
    """Close until both pads report contact, release the support, settle at F_d.

    Uses only what the hand measures (joint encoders, tactile sums). Returns "" on success
    or the reason of failure.
    """
    g, ctrl = config.grasp, config.controller
    layout = config.layout
    dt_close = 0.01
    q = plant.joints().copy()
    touching = [False, False]

    def pad_forces():
        m = plant.measure()
        return [pad_contact(t, layout, 0.0).force_n for t in (m.texels1, m.texels2)]

    for _ in range(int(2.0 / dt_close)):  # close, each finger stops at its first contact
        forces = pad_forces()
        for i in range(2):
            touching[i] = touching[i] or forces[i] >= g.contact_force_n
            if not touching[i]:
                q[2 * i] += g.close_speed_rad_s * dt_close
                q[2 * i + 1] = a0 - q[2 * i]
        if all(touching):
            break
        plant.command(q)
        plant.advance(dt_close)
    else:
        return f"{GRASP_FAILED}: the pads never touched the object"

    gain = 0.004  # rad/N: about the finger compliance along the grasp line over its lever
    released = False
    support = plant.object_pose()
    target_n = g.squeeze_force_n if g.squeeze_force_n is not None else ctrl.force_target_n
    for i_sq in range(g.max_squeeze_steps):
        forces = pad_forces()
        if released:
            fault = _fault(plant, support, config.drop_distance_m)
            if fault:
                return f"{fault} (during the blind grasp)"
        errors = [target_n - f for f in forces]
        if released and all(abs(e) < g.squeeze_tolerance_n for e in errors):
            return ""
        for i in range(2):
            q[2 * i] += 0.6 * gain * errors[i]
            q[2 * i + 1] = a0 - q[2 * i]
        plant.command(q)
        plant.advance(config.plant.motion_time_s)
        if not released and min(forces) > 0.5 * target_n:
            plant.release_object()
            released = True
            plant.advance(g.settle_s)
    if not released:
        return f"{GRASP_FAILED}: the grasp force never reached F_d / 2"
    return f"{GRASP_FAILED}: the grasp force did not settle at F_d"


def run(config: RunConfig, sink=None, progress=None, stop_requested=None) -> RunSummary:
    """Blind grasp, then every protocol segment; everything recorded goes to ``sink``.

    ``stop_requested`` (a callable) is polled once per iteration; when it returns True the
    run raises KeyboardInterrupt there, between two iterations, so that the sink can be
    finished cleanly (a Ctrl-C handler sets it: an interrupt raised inside the physics
    engine's callbacks would otherwise be swallowed by them).
    """
    sink = sink or NullSink()
    rng = np.random.default_rng(config.seed)
    q_open, pose, a0 = grasp_pose(config, rng)
    plant = Plant(config.hand, config.plant, config.layout, config.sensor, config.spec, q_open, pose, rng)
    wall = {"physics": 0.0, "sensor": 0.0, "controller": 0.0, "logging": 0.0, "grasp": 0.0}
    t0 = time.perf_counter()
    failure = blind_grasp(plant, config, a0)
    wall["grasp"] = time.perf_counter() - t0
    if failure:
        return RunSummary(config.spec.name, config.seed, False, failure, 0, (), plant.time_ns * 1e-9, wall, plant.steps)

    state = ControllerState()
    start_pose = plant.object_pose()
    summaries: list[SegmentSummary] = []
    reason = "complete"
    stop_run = False
    for seg_index, seg in enumerate(config.protocol):
        target = Target(seg.gamma_rad, seg.use_curvatures, seg_index)
        steps: list[StepRecord] = []
        seg_reason = ITERATION_LIMIT
        for _ in range(config.max_iterations_per_segment):
            if stop_requested is not None and stop_requested():
                raise KeyboardInterrupt
            t_a = time.perf_counter()
            meas = plant.measure()
            truth = plant.truth()
            t_b = time.perf_counter()
            state, cmd = step(state, meas, target, config.controller, config.hand, config.layout)
            t_c = time.perf_counter()
            sink.write_measurement(meas)
            sink.write_truth(truth)
            sink.write_step(cmd.record)
            t_d = time.perf_counter()
            steps.append(cmd.record)
            physics = 0.0
            if cmd.terminated:
                seg_reason = cmd.reason
            else:
                plant.command(cmd.q_target_rad)
                plant.advance()
                physics = time.perf_counter() - t_d
            timing = TimingRecord(meas.stamp_ns, cmd.record.iteration, t_c - t_b, physics, t_b - t_a, t_d - t_c)
            sink.write_timing(timing)
            wall["sensor"] += t_b - t_a
            wall["controller"] += t_c - t_b
            wall["logging"] += t_d - t_c
            wall["physics"] += physics
            if progress is not None:
                progress(seg_index, cmd.record)
            if cmd.terminated:
                break
            fault = _fault(plant, start_pose, config.drop_distance_m)
            if fault:
                seg_reason, stop_run = fault, True
                break
        else:
            seg_reason = ITERATION_LIMIT
        if cmd.record.termination.startswith(("contact lost", "degenerate")):
            stop_run = True
            plant.advance(0.2)  # was the object let go? (truth, for the run's reason only)
            fault = _fault(plant, start_pose, config.drop_distance_m)
            seg_reason = f"{fault} ({cmd.record.termination})" if fault else seg_reason
        summaries.append(_segment_summary(seg_index, seg, steps, seg_reason, plant, state, start_pose))
        if stop_run:
            reason = seg_reason
            break
        plant.advance()  # the hand holds still for one motion time between segments
    total = sum(s.iterations for s in summaries)
    return RunSummary(config.spec.name, config.seed, not stop_run, reason, total, tuple(summaries),
                      plant.time_ns * 1e-9, wall, plant.steps)


def _fault(plant: Plant, start_pose, drop_distance_m: float) -> str:
    if not plant.finite():
        return DIVERGED
    pose = plant.object_pose()
    moved = float(np.hypot(*(pose[:2] - start_pose[:2])))
    if moved > drop_distance_m:
        return f"{DROPPED}: it moved {moved * 1e3:.1f} mm from the grasp"
    return ""


def _segment_summary(index, seg, steps, reason, plant, state, start_pose) -> SegmentSummary:
    forces = np.array([s.force_n for s in steps if s.d_m == s.d_m])
    return SegmentSummary(
        segment=index,
        gamma_target_rad=seg.gamma_rad,
        use_curvatures=seg.use_curvatures,
        iterations=len(steps),
        mean_force_n=float(forces.mean()) if len(forces) else math.nan,
        force_variance_n2=float(forces.var()) if len(forces) else math.nan,
        gamma_estimated_rad=float(state.gamma_rad),
        gamma_true_rad=float(plant.object_pose()[2] - start_pose[2]),
        termination=reason,
    )


def build_config(object_name: str = "ellipse", size: str | None = None, mass_g: float | None = None,
                 corner_radius_mm: float | None = None, protocol: str | None = None,
                 controller: ControllerParams | None = None, gravity: bool = True,
                 max_iterations: int | None = None, seed: int = 0) -> RunConfig:
    """A run configuration from command-line values (paper units); ValueError when invalid."""
    from .objects import make_object

    spec = make_object(object_name, size, mass_g, corner_radius_mm)
    plant = PlantParams() if gravity else replace(PlantParams(), gravity_m_s2=(0.0, 0.0))
    config = RunConfig(spec, controller=controller or ControllerParams(), plant=plant, seed=int(seed),
                       protocol=parse_protocol(protocol) if protocol else PAPER_PROTOCOL)
    if max_iterations is not None:
        config = replace(config, max_iterations_per_segment=int(max_iterations))
    grasp_pose(config, np.random.default_rng(0))  # fails early when the object does not fit the hand
    return config


def simulate(config: RunConfig, output, progress=None, stop_requested=None) -> RunSummary:
    """Run and write the recording to ``output`` (temporary name, renamed when finished)."""
    from .recording import RecordingWriter

    with RecordingWriter(
        output,
        run_metadata=config.to_metadata(),
        sensor_metadata=config.layout.to_metadata() | config.sensor.to_metadata(),
        hand_metadata=config.hand.to_metadata(),
    ) as writer:
        summary = run(config, writer, progress, stop_requested)
        extra = {"sim_time_s": repr(summary.sim_time_s), "segments": str(len(summary.segments))}
        writer.close(RunStatus(True, summary.reason, summary.iterations, extra))
    return summary


__all__ = ["PAPER_PROTOCOL", "RunConfig", "RunSummary", "Segment", "SegmentSummary", "GraspParams",
           "parse_protocol", "format_protocol", "run", "simulate", "build_config", "NullSink"]
