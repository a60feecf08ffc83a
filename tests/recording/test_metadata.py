"""The one codec of the tactile.* metadata (recording.metadata): round trips, bad keys, assumptions."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_cli.run.config import RunConfig
from tactile_cli.errors import RecordingError
from tactile_cli.model.hand import HandGeometry
from tactile_cli.model.objects import make_object
from tactile_cli.model.pad import PadLayout
from tactile_cli.controller.params import ControllerParams
from tactile_cli.recording.metadata import (META_FORMAT, META_HAND, META_RUN, META_SENSOR, META_STATUS, STATUS_KEYS, decode,
                                            encode_status, literal)
from tactile_cli.run.metadata import run_metadata
from tactile_cli.recording.schema import FORMAT_VERSION
from tactile_cli.model.records import Ending, RunStatus


def test_a_run_round_trips_through_the_codec():
    config = RunConfig(make_object("rounded-rectangle", "40x25", corner_radius_mm=8),
                       controller=ControllerParams(force_target_n=3.0, window=12, fit_method="tangent",
                                                   joint_stiffness_nm_per_rad=(math.inf, 8.0)),
                       hand=HandGeometry(l1_m=0.09), layout=PadLayout(force_per_count_n=1e-3), seed=4)
    meta = run_metadata(config)
    assert all(isinstance(k, str) and isinstance(v, str) for record in meta.values() for k, v in record.items())
    info = decode(meta)
    assert info.controller == config.controller and info.hand == config.hand and info.layout == config.layout
    assert info.seed == 4 and info.object_name == "rounded-rectangle" and info.protocol == "+5c,-5c,+5,+0"
    spec = info.object_spec
    assert (spec.kind, spec.width_m, spec.height_m) == ("rounded-rectangle", 0.040, 0.025)
    assert spec.corner_radius_m == pytest.approx(0.008)
    assert info.assumptions == ()


def test_a_polygon_is_rebuilt_from_its_vertices():
    vertices = [[10.0, 0.0], [0.0, 10.0], [-10.0, -10.0]]
    info = decode({META_RUN: {"object": "tri", "object_kind": "polygon", "object_width_mm": "20",
                              "object_height_mm": "20", "object_corner_radius_mm": "0.0",
                              "object_vertices_mm": json.dumps(vertices)}})
    np.testing.assert_allclose(info.object_spec.outline(), np.array(vertices) * 1e-3)
    assert decode({}).object_spec is None


def test_a_recording_without_metadata_is_decoded_with_every_assumption_said():
    info = decode({})
    from tactile_cli.plant.profiles import PROFILES

    sdh2 = PROFILES["sdh2"].hand_calibration(*PROFILES["sdh2"].defaults(), PadLayout())
    assert info.controller == ControllerParams().resolved(*sdh2)  # the default twin's hand, said out loud:
    assert info.hand == HandGeometry() and info.layout == PadLayout()
    text = " | ".join(info.assumptions)
    assert "no tactile.run" in text and "no tactile.hand" in text and "no tactile.sensor" in text
    assert "400, 80 N m/rad" in text and "no hand calibration: assumed the sdh2 twin's nominal pads" in text
    partial = decode({META_RUN: {"controller.window": "12"}})
    assert partial.controller.window == 12
    assert any("controller.force_target_n" in a for a in partial.assumptions)


@pytest.mark.parametrize("record, key, value, words", [
    (META_RUN, "controller.window", "thirty", "controller.window"),
    (META_RUN, "controller.window", "2", r"window \(m\) must be an integer >= 3"),
    (META_RUN, "controller.force_target_n", "'4'", "controller.force_target_n"),
    (META_RUN, "controller.joint_stiffness_nm_per_rad", "(40.0,)", "joint_stiffness"),
    (META_RUN, "seed", "x", "seed"),
    (META_HAND, "l1_m", "__import__('os')", "l1_m"),
    (META_HAND, "l1_m", "-0.1", "l1_m"),
    (META_SENSOR, "force_per_count_n", "0", "force_per_count_n"),
    (META_STATUS, "iterations", "many", "iterations"),
])
def test_a_bad_key_is_an_error_naming_it(record, key, value, words):
    meta = run_metadata(RunConfig(make_object("ellipse")))
    meta[META_STATUS] = encode_status(RunStatus(True, Ending.COMPLETE, 3))
    meta[record] = {**meta[record], key: value}
    with pytest.raises(RecordingError, match=words) as info:
        decode(meta, "run.mcap")
    assert str(info.value).startswith("run.mcap: ")


def test_literal_reads_what_repr_writes_and_nothing_else():
    for value in (0.1, -3, math.inf, -math.inf, (40.0, 8.0), (math.inf, math.inf), "rolling", True, None, [1, 2]):
        assert literal(repr(value)) == value
    assert math.isnan(literal("nan"))
    for bad in ("os.system('x')", "1 + 2", "[x for x in y]", "-'a'", ""):
        with pytest.raises(ValueError):
            literal(bad)


def test_status_round_trips_typed():
    from tactile_cli.model.outcomes import Stop, Termination

    for status in (RunStatus(False, Ending.INTERRUPTED, 7),
                   RunStatus(False, Ending.ERROR, 2, error="RuntimeError: boom"),
                   RunStatus(True, Ending.STOPPED, 9, stop=Stop(Termination.DROPPED, "it moved 20.1 mm from the grasp"),
                             sim_time_s=1.5, segments=2, segments_reached=1, friction_needed=(0.07, 0.1)),
                   RunStatus(True, Ending.COMPLETE, 500, sim_time_s=40.5, segments=4, segments_reached=4,
                             friction_needed=(0.07, 0.07, 0.09, 0.05))):
        meta = {META_FORMAT: {"format_version": FORMAT_VERSION}, META_STATUS: encode_status(status)}
        assert set(meta[META_STATUS]) == set(STATUS_KEYS)
        assert decode(meta).status == status


def test_a_status_of_this_format_without_a_key_is_an_error_older_formats_may_lack_the_counts():
    full = encode_status(RunStatus(True, Ending.COMPLETE, 3, sim_time_s=1.0, segments=1, segments_reached=1))
    for key in STATUS_KEYS:
        cut = {k: v for k, v in full.items() if k != key}
        with pytest.raises(RecordingError, match=f"tactile.status: {key} = None: missing"):
            decode({META_FORMAT: {"format_version": FORMAT_VERSION}, META_STATUS: cut}, "run.mcap")
    old = {"complete": "true", "reason": "complete", "iterations": "3"}
    status = decode({META_FORMAT: {"format_version": "2"}, META_STATUS: old}).status
    assert (status.ending, status.iterations, status.segments) == (Ending.COMPLETE, 3, None)


def test_a_value_the_dataclass_refuses_names_the_file_given_as_a_path(tmp_path):
    """Found by the fuzz test: a bit flip in controller.fit_method, the file given as a Path."""
    meta = run_metadata(RunConfig(make_object("ellipse")))
    meta[META_RUN] = {**meta[META_RUN], "controller.fit_method": "'rollinf'"}
    with pytest.raises(RecordingError, match="fit_method must be one of") as info:
        decode(meta, tmp_path / "run.mcap")
    assert str(info.value).startswith(f"{tmp_path / 'run.mcap'}: ")
