"""Phases of a real run (recording/phases.py): ranges, marker topics, the timeline of a recording."""

from __future__ import annotations

import pytest

from tactile_cli.errors import RecordingError, SelectionError
from tactile_cli.recording.containers import open_source
from tactile_cli.recording.phases import PhaseRanges, PhaseSpan, PhaseTopic, parse_phases, timeline_of
from tactile_cli.recording.rosmsgs import typestore
from tactile_cli.recording import read_recording
from tests.conftest import SAMPLES
from tests.helpers import rosbags as RB
from tests.helpers import samples as S

SAMPLE_BAG = SAMPLES / "driver-layout" / "ellipse.bag"
NS = 1_000_000_000


# ------------------------------------------------------------------------------ ranges


def test_ranges_parse():
    r = parse_phases("0-31.5:with, 31.5-:without")
    assert r.spans == (PhaseSpan(0.0, 31.5, True), PhaseSpan(31.5, None, False))
    assert r.text == "0-31.5:with,31.5-:without"
    assert parse_phases(["0-10:WITH", "12-20:without,20-:with"]).spans[1] == PhaseSpan(12.0, 20.0, False)


@pytest.mark.parametrize("text, why", [
    ("0-10:wit", "expected START-END:with"), ("10-5:with", "the end must come after the start"),
    ("0-:with,5-10:without", "overlap"), ("0-10:with,5-20:without", "overlap"), ("-1-3:with", "expected"),
    ("0-10", "expected"), ("", "expected"), ("0-nan:with", "expected")])
def test_bad_ranges_say_why(text, why):
    with pytest.raises(ValueError, match=why):
        parse_phases(text)


def test_bad_kinds_are_refused():
    for value in (3, None, [1, 2], {"a": 1}):
        with pytest.raises(ValueError):
            parse_phases(value)


def test_a_timeline_counts_from_the_first_message():
    with open_source(SAMPLE_BAG) as src:
        first = src.start_ns()
    tl = timeline_of(SAMPLE_BAG, parse_phases("0-20.15:with,20.15-:without"))
    assert tl.start_ns == first
    assert tl.mode_at(first) is True and tl.mode_at(first + round(20.15 * NS) - 1) is True
    assert tl.mode_at(first + round(20.15 * NS)) is False and tl.mode_at(first + 10 ** 6 * NS) is False
    assert tl.mode_at(first - 1) is None
    gap = timeline_of(SAMPLE_BAG, parse_phases("1-2:with,3-4:without"))
    assert gap.mode_at(first + round(2.5 * NS)) is None and gap.at(first + round(3.5 * NS)) == 1
    assert gap.describe() == "1-2:with, 3-4:without"


def test_the_first_message_is_that_of_every_topic(tmp_path):
    """The start of a bag is its first message on any topic, from its index or its messages."""
    ms = read_recording(SAMPLES / "ellipse.mcap", topics="measurements").measurements[:5]
    for container in RB.CONTAINERS:
        path = RB.write(ms, tmp_path / container, container)
        with open_source(path) as src:
            times = [t for _, t, _ in src.messages(list(src.topics))]
            assert src.start_ns() == min(times)
            assert src.time_range() == (min(times), max(times))


# ----------------------------------------------------------------------------- markers


def _with_markers(tmp_path, markers, container="bag", kind="std_msgs/msg/Bool", topic="/mode"):
    ms = read_recording(SAMPLES / "ellipse.mcap", topics="measurements").measurements[:20]
    ros1 = container in ("bag", "mcap-ros1")
    tmp_path.mkdir(parents=True, exist_ok=True)
    T = typestore(ros1).types
    msgs = RB.driver_messages(ms, ros1)
    for i, value in markers:
        msgs.append((topic, ms[i].stamp_ns, kind, T[kind](data=value)))
    return ms, RB.write(ms, tmp_path / "run", container, messages=sorted(msgs, key=lambda m: m[1]))


@pytest.mark.parametrize("container", ["bag", "rosbag2-mcap", "mcap-cdr"])
def test_bool_markers(tmp_path, container):
    ms, path = _with_markers(tmp_path, [(0, True), (3, True), (8, False), (9, False)], container)
    tl = timeline_of(path, PhaseTopic("/mode"))
    assert [(p.start_ns, p.use_curvatures) for p in tl.phases] == [(ms[0].stamp_ns, True), (ms[8].stamp_ns, False)]
    assert tl.phases[0].end_ns == ms[8].stamp_ns and tl.mode_at(ms[19].stamp_ns + 10 ** 9) is False
    assert tl.source == "the markers of /mode"


def test_string_markers_and_a_pause(tmp_path):
    ms, path = _with_markers(tmp_path, [(2, "with"), (5, "idle"), (7, "Without curvatures"), (12, "true")],
                             kind="std_msgs/msg/String")
    tl = timeline_of(path, PhaseTopic("/mode"))
    assert [(p.start_ns, p.end_ns, p.use_curvatures) for p in tl.phases][:2] == [
        (ms[2].stamp_ns, ms[5].stamp_ns, True), (ms[7].stamp_ns, ms[12].stamp_ns, False)]
    assert tl.phases[2].use_curvatures is True
    assert tl.mode_at(ms[1].stamp_ns) is None and tl.mode_at(ms[6].stamp_ns) is None


def test_marker_topics_that_cannot_be_read(tmp_path):
    _, path = _with_markers(tmp_path, [(0, True)])
    with pytest.raises(SelectionError, match=r"no topic /nope \(marker topics: /mode \(std_msgs/msg/Bool\)\)") as e:
        timeline_of(path, PhaseTopic("/nope"))
    assert e.value.field == "phase_topic" and e.value.value == "/mode"
    with pytest.raises(SelectionError, match="has type sensor_msgs/msg/JointState, expected std_msgs/Bool"):
        timeline_of(path, PhaseTopic("/joint_states"))
    _, idle = _with_markers(tmp_path / "idle", [(0, "idle")], kind="std_msgs/msg/String")
    with pytest.raises(RecordingError, match="holds no marker of a mode"):
        timeline_of(idle, PhaseTopic("/mode"))


def test_the_sample_bag_has_its_phases():
    """The sample's markers are the starts of its run's protocol segments (2 with, 2 without)."""
    rec = read_recording(SAMPLES / "ellipse.mcap")
    tl = timeline_of(SAMPLE_BAG, PhaseTopic("/controller/use_curvatures"))
    switch = next(s for s in rec.steps if not s.use_curvatures)
    assert [p.use_curvatures for p in tl.phases] == [True, False]
    assert tl.phases[0].start_ns == rec.steps[0].stamp_ns and tl.phases[1].start_ns == switch.stamp_ns
    assert all(tl.mode_at(s.stamp_ns) is s.use_curvatures for s in rec.steps)
    # the same phases as time ranges, split between the run's last step with curvatures and its
    # first without (as docs/real-hand.md gives them), from the bag's first message (rosbags)
    bag = S.bag(SAMPLE_BAG)
    at = S.switch_s(S.steps(SAMPLES / "ellipse.mcap"), bag.first_ns)
    ranges = timeline_of(SAMPLE_BAG, parse_phases(f"0-{at}:with,{at}-:without"))
    assert ranges.start_ns == bag.first_ns
    assert all(ranges.mode_at(s.stamp_ns) is s.use_curvatures for s in rec.steps)
    # the bag starts with the first tactile frame, logged 0.3 ms after its stamp, before the joints
    first = rec.measurements[0]
    assert bag.first_ns == first.frame_stamp_ns + 300_000 < first.stamp_ns
    assert isinstance(parse_phases(PhaseRanges(())), PhaseRanges)
