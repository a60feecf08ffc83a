"""The experiment loop: blind grasp, then the protocol of Section IV, plant <-> controller.

One loop owns the run: measure (joints + texels) -> controller step -> command the servos
-> let them move for the motion time -> next iteration, until each protocol segment's
termination condition; every measurement, step, truth sample and timing goes to the sink
(the recording). The controller never sees the plant; the runner reads the plant's truth
only to record it and to detect a dropped object or diverged physics, and, in the oracle
ablation alone (``curvatures = "oracle"``), to hand stage 2 the true curvature at each
contact of the same iteration through the step's explicit, recorded ``oracle_curvature``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .config import RunConfig, Segment
from ..controller.step import ControllerState, Target, step
from ..errors import ParameterError
from ..estimation.noslip import FrictionNeeded
from .grasp import blind_grasp, grasp_pose
from ..model.outcomes import Kind, Stop, Termination
from ..offline.figures import figures_of, has_contact_line
from ..plant.world import Plant
from ..recording import RecordingWriter
from .metadata import run_metadata
from ..model.records import Ending, RunStatus, StepRecord, TimingRecord


@dataclass(frozen=True)
class SegmentSummary:
    """One protocol segment as it ran (figures over its steps with a measured contact line)."""

    segment: int
    gamma_target_rad: float
    use_curvatures: bool
    iterations: int
    mean_force_n: float
    force_variance_n2: float
    gamma_estimated_rad: float
    gamma_true_rad: float
    stop: Stop
    stage2_iterations: int = 0  # iterations that used at least one local curvature (stage 1 of the record)
    friction_needed: float = math.nan  # the largest tan(contact line, pad normal) measured (estimation.noslip)

    @property
    def termination(self) -> str:
        return self.stop.text


@dataclass(frozen=True)
class WallTimes:
    """Wall-clock seconds a run spent in each part: ``physics`` every plant motion after the
    grasp (an iteration's, and the holds between segments), ``sensor`` the measurements and
    the truth, ``controller`` Algorithm 1's steps, ``logging`` every message written during
    the iterations (the timing messages too), ``grasp`` the blind grasp. Not in any part: the
    plant's construction, opening and closing the recording, the per-iteration fault check."""

    physics: float = 0.0
    sensor: float = 0.0
    controller: float = 0.0
    logging: float = 0.0
    grasp: float = 0.0

    @property
    def total(self) -> float:
        return self.physics + self.sensor + self.controller + self.logging + self.grasp


@dataclass(frozen=True)
class RunSummary:
    """How a run went. ``ended`` is what stopped it before the end of its protocol (None: it
    ran every segment); ``complete`` is ``ended is None``."""

    object: str
    seed: int
    segments: tuple[SegmentSummary, ...]
    iterations: int
    sim_time_s: float
    ended: Stop | None = None
    wall: WallTimes = WallTimes()
    physics_steps: int = 0

    @property
    def complete(self) -> bool:
        return self.ended is None

    @property
    def reason(self) -> str:
        return "complete" if self.ended is None else self.ended.text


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


def make_plant(config: RunConfig):
    """The plant of a run and the distal angle of its grasp (seeded by ``config.seed``)."""
    rng = np.random.default_rng(config.seed)
    q_open, pose, a0 = grasp_pose(config, rng)
    plant = Plant(config.hand, config.plant, config.layout, config.sensor, config.spec, q_open, pose, rng)
    return plant, a0


def run(config: RunConfig, sink=None, progress=None, stop_requested=None) -> RunSummary:
    """Blind grasp, then every protocol segment; everything recorded goes to ``sink``.

    ``stop_requested`` (a callable) is polled once per iteration; when it returns True the
    run raises KeyboardInterrupt there, between two iterations, so that the sink can be
    finished cleanly (a signal handler sets it: an interrupt raised inside the physics
    engine's callbacks would otherwise be swallowed by them).
    """
    sink = sink or NullSink()
    plant, a0 = make_plant(config)
    check_oracle(config, plant)
    wall = dict.fromkeys(("physics", "sensor", "controller", "logging", "grasp"), 0.0)
    t0 = time.perf_counter()
    drop = config.drop_distance_m
    failure = blind_grasp(plant, config, a0, lambda support: _fault(plant, support, drop), stop_requested)
    wall["grasp"] = time.perf_counter() - t0
    if failure is not None:
        return RunSummary(config.spec.name, config.seed, (), 0, plant.time_ns * 1e-9, failure, WallTimes(**wall),
                          plant.steps)

    state = ControllerState()
    start_pose = plant.object_pose()
    summaries: list[SegmentSummary] = []
    ended = None
    for index, seg in enumerate(config.protocol):
        target = Target(seg.gamma_rad, seg.use_curvatures, index, config.max_iterations_per_segment)
        state, steps, stop = _segment(plant, state, target, config, sink, wall, progress, stop_requested, start_pose)
        if stop.termination in (Termination.CONTACT_LOST, Termination.DEGENERATE):
            t0 = time.perf_counter()
            plant.advance(0.2)  # was the object let go? (truth, for the run's reason only)
            wall["physics"] += time.perf_counter() - t0
            fault = _fault(plant, start_pose, drop)
            stop = Stop(fault.termination, fault.detail, stop) if fault is not None else stop
        summaries.append(_segment_summary(index, seg, steps, stop, plant, state, start_pose))
        if stop.termination.ends_run:
            ended = stop
            break
        t0 = time.perf_counter()
        plant.advance()  # the hand holds still for one motion time between segments
        wall["physics"] += time.perf_counter() - t0
    total = sum(s.iterations for s in summaries)
    return RunSummary(config.spec.name, config.seed, tuple(summaries), total, plant.time_ns * 1e-9, ended,
                      WallTimes(**wall), plant.steps)


def check_oracle(config: RunConfig, plant) -> None:
    """ParameterError (``curvatures``) when the oracle is asked of a plant without truth."""
    if config.curvatures == "oracle" and not getattr(plant, "has_truth", False):
        raise ParameterError("curvatures = oracle needs the plant's true contacts, and this plant has no truth "
                             "(the oracle is for simulated runs only)", field="curvatures")


def oracle_curvatures(truth) -> tuple[float, float]:
    """The true curvature (1/m) of the object's outline at each finger's true contact."""
    return truth.contact_curvature_per_m(0), truth.contact_curvature_per_m(1)


def _segment(plant, state, target, config, sink, wall, progress, stop_requested, start_pose):
    """Iterate one protocol segment until it stops; returns (state, its steps, its Stop)."""
    steps: list[StepRecord] = []
    oracle = config.curvatures == "oracle"
    while True:
        if stop_requested is not None and stop_requested():
            raise KeyboardInterrupt
        t_a = time.perf_counter()
        meas = plant.measure()
        truth = plant.truth()
        t_b = time.perf_counter()
        state, cmd = step(state, meas, target, config.controller, config.hand, config.layout,
                          oracle_curvatures(truth) if oracle else None)
        t_c = time.perf_counter()
        sink.write_measurement(meas)
        sink.write_truth(truth)
        sink.write_step(cmd.record)
        t_d = time.perf_counter()
        steps.append(cmd.record)
        physics = 0.0
        if cmd.stop is None:
            plant.command(cmd.q_target_rad)
            plant.advance()
            physics = time.perf_counter() - t_d
        t_e = time.perf_counter()
        sink.write_timing(TimingRecord(meas.stamp_ns, cmd.record.iteration, t_c - t_b, physics, t_b - t_a, t_d - t_c))
        wall["sensor"] += t_b - t_a
        wall["controller"] += t_c - t_b
        wall["logging"] += t_d - t_c + time.perf_counter() - t_e  # the timing message too (its record cannot hold it)
        wall["physics"] += physics
        if progress is not None:
            progress(target.segment, cmd.record)
        if cmd.stop is not None:
            return state, steps, cmd.stop
        fault = _fault(plant, start_pose, config.drop_distance_m)
        if fault is not None:
            return state, steps, fault


def _fault(plant, start_pose, drop_distance_m: float) -> Stop | None:
    if not plant.finite():
        return Stop(Termination.DIVERGED)
    pose = plant.object_pose()
    moved = float(np.hypot(pose[0] - start_pose[0], pose[1] - start_pose[1]))
    if moved > drop_distance_m:
        return Stop(Termination.DROPPED, f"it moved {moved * 1e3:.1f} mm from the grasp")
    return None


def _segment_summary(index: int, seg: Segment, steps, stop: Stop, plant, state, start_pose) -> SegmentSummary:
    figures = figures_of(steps)
    needed = FrictionNeeded()
    for s in steps:
        if has_contact_line(s):
            needed.add(s.p_contact_w, s.normal_w)
    return SegmentSummary(
        segment=index,
        gamma_target_rad=seg.gamma_rad,
        use_curvatures=seg.use_curvatures,
        iterations=figures.iterations,
        mean_force_n=figures.mean_force_n,
        force_variance_n2=figures.force_variance_n2,
        gamma_estimated_rad=float(state.gamma_rad),
        gamma_true_rad=float(plant.object_pose()[2] - start_pose[2]),
        stop=stop,
        stage2_iterations=figures.curvature_iterations,
        friction_needed=needed.value,
    )


def run_status(summary: RunSummary) -> RunStatus:
    """The ``tactile.status`` of a finished run."""
    reached = sum(seg.stop.kind is Kind.SUCCESS for seg in summary.segments)
    ending, stop = (Ending.COMPLETE, None) if summary.ended is None else (Ending.STOPPED, summary.ended)
    return RunStatus(True, ending, summary.iterations, stop=stop, sim_time_s=summary.sim_time_s,
                     segments=len(summary.segments), segments_reached=reached,
                     friction_needed=tuple(seg.friction_needed for seg in summary.segments))


def simulate(config: RunConfig, output, progress=None, stop_requested=None, force: bool = False, sink=None) -> RunSummary:
    """Run and write the recording to ``output`` (temporary name, renamed when finished).

    ``sink`` (optional) wraps the recording writer: ``sink(writer)`` returns the sink the run
    writes to (e.g. one that also keeps the timing messages, for a benchmark)."""
    with RecordingWriter(output, metadata=run_metadata(config), force=force) as writer:
        summary = run(config, writer if sink is None else sink(writer), progress, stop_requested)
        writer.close(run_status(summary))
    return summary


__all__ = ["RunSummary", "SegmentSummary", "WallTimes", "NullSink", "check_oracle", "make_plant", "oracle_curvatures",
           "run", "run_status", "simulate"]
