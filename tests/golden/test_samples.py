"""The committed sample recordings against what the code computes today.

Across numeric platforms (another CPU, other numeric kernels) the integers and texts of a
run are equal and its floats agree within :data:`tactile_cli.recording.platform.FLOAT_TOLERANCE`;
those comparisons run everywhere. To the bit, a result is only reproducible on the numeric
platform it was made on: those comparisons run only where the sample's ``tactile.platform``
fingerprint is this machine's, and are skipped (with the first difference) elsewhere.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader

from tactile_cli.cli import cli
from tactile_cli.controller.perception import ControllerState
from tactile_cli.controller.step import Target, step
from tactile_cli.recording import META_PLATFORM, decode, read_recording
from tactile_cli.recording.platform import same_platform

from .compare import first_difference, same_bits

SAMPLES = Path(__file__).resolve().parents[2] / "recordings"
NAMES = ("circle", "ellipse", "rounded-rectangle", "egg")
#: the topics a run writes deterministically (not the wall-clock timing)
DETERMINISTIC = ("/joint_states", "/tactile_data", "/manipulation/step", "/truth/object_pose", "/truth/contacts")


def replay(rec):
    """The controller's step records for a recording's measurements (its own parameters and targets)."""
    info = decode(rec.metadata)
    limit = int(info.run["max_iterations_per_segment"])
    state, out = ControllerState(), []
    for meas, recorded in zip(rec.measurements, rec.steps):
        target = Target(recorded.gamma_target_rad, recorded.use_curvatures, recorded.segment, limit)
        state, cmd = step(state, meas, target, info.controller, info.hand, info.layout)
        out.append(cmd.record)
    return out


def need_same_platform(rec):
    same, why = same_platform(rec.metadata.get(META_PLATFORM))
    if not same:
        pytest.skip(f"bit-exact comparison needs the numeric platform the sample was made on ({why})")


@pytest.fixture(scope="module", params=NAMES)
def sample(request):
    return read_recording(SAMPLES / f"{request.param}.mcap")


def test_the_samples_replay_through_the_controller(sample):
    """The controller is a pure function of the recorded measurements: every step record of a
    sample comes out again (integers and texts equal, floats within the tolerance)."""
    assert len(sample.measurements) == len(sample.steps) > 100
    for recorded, fresh in zip(sample.steps, replay(sample)):
        found = first_difference(fresh, recorded, f"iteration {recorded.iteration}")
        assert found is None, found


def test_the_samples_replay_through_the_controller_to_the_bit(sample):
    need_same_platform(sample)
    for recorded, fresh in zip(sample.steps, replay(sample)):
        assert same_bits(fresh, recorded), recorded.iteration


def raw_messages(path):
    with open(path, "rb") as f:
        out: dict[str, list] = {}
        for _, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, message.data))
    return out


@pytest.fixture(scope="module")
def fresh_ellipse(tmp_path_factory):
    out = tmp_path_factory.mktemp("golden") / "ellipse.mcap"
    result = CliRunner().invoke(cli, ["simulate", "--quiet", "--object", "ellipse", "-o", str(out)],
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return out


def test_a_fresh_run_is_the_committed_sample(fresh_ellipse):
    """``recordings/ellipse.mcap`` is what ``recordings/make.sh`` gives today: the same messages
    on every topic but the timing (floats within the tolerance), the same parameters and status."""
    committed, fresh = read_recording(SAMPLES / "ellipse.mcap"), read_recording(fresh_ellipse)
    for kind in ("measurements", "steps", "truth"):
        a, b = getattr(committed, kind), getattr(fresh, kind)
        assert len(a) == len(b), kind
        for i, (x, y) in enumerate(zip(a, b)):
            found = first_difference(y, x, f"{kind}[{i}]")
            assert found is None, found
    a, b = raw_messages(SAMPLES / "ellipse.mcap"), raw_messages(fresh_ellipse)
    for topic in DETERMINISTIC:
        assert [t for t, _ in a[topic]] == [t for t, _ in b[topic]], topic
    for name in ("tactile.run", "tactile.sensor", "tactile.hand", "tactile.status", "tactile.format"):
        assert committed.metadata.get(name) == fresh.metadata.get(name), name


def test_a_fresh_run_is_the_committed_sample_to_the_bit(fresh_ellipse):
    committed = read_recording(SAMPLES / "ellipse.mcap")
    need_same_platform(committed)
    a, b = raw_messages(SAMPLES / "ellipse.mcap"), raw_messages(fresh_ellipse)
    for topic in DETERMINISTIC:
        assert a[topic] == b[topic], topic


# --- the ideal profile against the readings of the plant before the profiles existed

REFERENCE = Path(__file__).parent / "data" / "ideal_reference.npz"


class Keep:
    def __init__(self):
        self.m, self.f = [], []

    def write_measurement(self, m):
        self.m.append(m)

    def write_step(self, s):
        self.f.append(s.force_n)

    def write_truth(self, t):
        pass

    def write_timing(self, t):
        pass


#: the first plant's physics step, at which the reference was recorded (the ``ideal`` profile's
#: default is now its converged step, 0.5 ms; its tactile frame averages 10 ms, 5 steps of 2 ms)
FIRST_PLANT_DT_S = 0.002


def _ideal_run(name, protocol, seed):
    from tactile_cli.model.objects import make_object
    from tactile_cli.plant.ideal.params import PlantParams
    from tactile_cli.run.config import RunConfig, parse_protocol
    from tactile_cli.run.runner import run

    k = Keep()
    run(RunConfig(make_object(name), protocol=parse_protocol(protocol), seed=seed, profile="ideal",
                  plant=PlantParams(dt_s=FIRST_PLANT_DT_S)), k)
    return k


def _check_reference(ref, prefix, k, with_stamps_and_forces=True):
    texels = np.array([[m.texels1, m.texels2] for m in k.m])
    assert np.array_equal(ref[f"{prefix}_texels"], texels)  # integers: equal everywhere
    found = first_difference(np.array([m.joints_rad for m in k.m]), ref[f"{prefix}_joints_rad"], "joints")
    assert found is None, found
    if with_stamps_and_forces:
        assert np.array_equal(ref[f"{prefix}_stamp_ns"], [m.stamp_ns for m in k.m])
        found = first_difference(np.array(k.f), ref[f"{prefix}_force_n"], "force")
        assert found is None, found
        assert all(m.tactile_stamp_ns is None for m in k.m)


def test_ideal_gives_the_readings_of_the_plant_before_the_profiles():
    """tests/golden/data/ideal_reference.npz holds the first plant's readings
    (tests/golden/data/make_ideal_reference.py), made at its 2 ms physics step: the ``ideal``
    profile run at that step (set explicitly: its default is now the converged 0.5 ms) must
    reproduce them, so the first plant stays reproducible."""
    _check_reference(np.load(REFERENCE), "circle", _ideal_run("circle", "+2c,0", 3))


@pytest.mark.slow
def test_ideal_default_ellipse_is_the_reference():
    _check_reference(np.load(REFERENCE), "ellipse", _ideal_run("ellipse", "+5c,-5c,+5,0", 0), False)
