"""What real SDH2 setups record, in every container, read by fit, report, replay and info.

The fixtures are written by ``rosbags`` from the driver's own message definitions
(:mod:`tests.helpers.rosbags`): the same samples as a recording of this tool must give the same
circles in each container.
"""

from __future__ import annotations

import pathlib
import shutil

import numpy as np
import pytest

from tests.helpers import rosbags as fx
from tests.helpers.cli import invoke, strict_json
from tactile_cli.recording import RecordingError, Selection, SelectionError, open_recording, read_recording

SAMPLE = pathlib.Path(__file__).resolve().parents[2] / "recordings" / "ellipse.mcap"


@pytest.fixture(scope="module")
def sample():
    return read_recording(SAMPLE, topics="measurements")


@pytest.fixture(scope="module")
def own_fit():
    """The sample's own fit by the rolling estimate (which reads no frame stamps: the driver's
    layout stamps the frames on its own clock, which the pad model reads)."""
    return strict_json(invoke("fit", SAMPLE, "--method", "rolling", "--format", "json").stdout)


@pytest.fixture(scope="module")
def fixtures(sample, tmp_path_factory):
    folder = tmp_path_factory.mktemp("driver")
    return {c: fx.write(sample.measurements, folder / c.replace("-", "_"), c) for c in fx.CONTAINERS}


@pytest.mark.parametrize("container", fx.CONTAINERS)
def test_driver_layout_gives_the_same_samples_in_every_container(fixtures, sample, container):
    rec = read_recording(fixtures[container], topics="measurements")
    assert len(rec.measurements) == len(sample.measurements)
    for a, b in zip(rec.measurements, sample.measurements):
        assert a.stamp_ns == b.stamp_ns
        np.testing.assert_array_equal(a.joints_rad, b.joints_rad)
        np.testing.assert_array_equal(a.texels1, b.texels1)
        np.testing.assert_array_equal(a.texels2, b.texels2)
        assert 1_000_000 <= a.tactile_stamp_ns - a.stamp_ns < 4_000_000  # the frame's own stamp
    # the in-between frames are expected at these rates: no warning about them
    assert not [w for w in rec.warnings if "frames" in w]


@pytest.mark.parametrize("container", fx.CONTAINERS)
def test_fit_gives_the_same_circles_in_every_container(fixtures, own_fit, container):
    result = invoke("fit", fixtures[container], "--method", "rolling", "--format", "json")
    assert result.exit_code == 0, result.output
    j = strict_json(result.stdout)
    assert len(j["iterations"]) == len(own_fit["iterations"])
    for a, b in zip(j["fingers"], own_fit["fingers"]):
        assert a["radius_m"] == pytest.approx(b["radius_m"], rel=1e-12)
        assert a["center_o_m"] == pytest.approx(b["center_o_m"], rel=1e-12)
        assert a["points"] == b["points"]
    default = strict_json(invoke("fit", fixtures[container], "--format", "json").stdout)  # pad: the SDH2's assumed
    first = strict_json(invoke("fit", fixtures[fx.CONTAINERS[0]], "--format", "json").stdout)
    assert default["method"] == "pad" and default["fingers"] == first["fingers"]  # every container alike
    assert any("no hand calibration: assumed the sdh2 twin's nominal pads" in w for w in default["warnings"])
    # no calibration in a driver's recording: said once, on stderr and in the JSON
    assert "no tactile.sensor: assumed the SDH2 DSA 9205 calibration" in result.stderr
    assert result.stderr.count("no tactile.sensor") == 1
    assert any("no joint calibration" in w for w in j["warnings"])


@pytest.mark.parametrize("container", fx.CONTAINERS)
def test_report_replay_and_info_accept_every_container(fixtures, container, tmp_path):
    path = fixtures[container]
    rows = strict_json(invoke("report", path, "--format", "json").stdout)
    assert [r["use_curvatures"] for r in rows] == [None] and 3.0 < rows[0]["mean_force_n"] < 5.0
    result = invoke("replay", path, "--save", tmp_path / "r.rrd")
    assert result.exit_code == 0, result.output
    info = strict_json(invoke("info", path, "--format", "json").stdout)
    assert info["container"] == {"bag": "ROS 1 bag", "rosbag2-mcap": "rosbag2 (mcap)",
                                 "rosbag2-sqlite3": "rosbag2 (sqlite3)"}.get(container, "MCAP")
    assert info["encoding"] == ("ros1" if container in ("bag", "mcap-ros1") else "cdr")
    assert info["pads"] == {"matrices": [3, 5], "source": "the driver's layout"}
    assert set(info["loaded_matrices"]) == {"0", "1", "2", "3", "4", "5"}


def test_a_db3_without_definitions_uses_the_driver_types(fixtures, tmp_path):
    """A Humble-era sqlite3 bag carries no message definitions."""
    import sqlite3

    folder = tmp_path / "humble"
    shutil.copytree(fixtures["rosbag2-sqlite3"], folder)
    (db,) = folder.glob("*.db3")
    con = sqlite3.connect(db)
    con.execute("DROP TABLE IF EXISTS message_definitions")
    con.execute("UPDATE schema SET schema_version = 3")
    con.commit()
    con.close()
    from ruamel.yaml import YAML  # a dependency of rosbags

    yaml = YAML(typ="safe")
    meta = folder / "metadata.yaml"
    data = yaml.load(meta.read_text())
    info = data["rosbag2_bagfile_information"]
    info["version"] = 5
    info.pop("ros_distro", None)
    for topic in info["topics_with_message_count"]:
        topic["topic_metadata"].pop("type_description_hash", None)
        topic["topic_metadata"]["offered_qos_profiles"] = ""
    with meta.open("w") as f:
        yaml.dump(data, f)
    assert len(read_recording(folder, topics="measurements").measurements) > 100


def test_several_candidate_topics_are_listed_and_chosen(sample, tmp_path):
    msgs = fx.driver_messages(sample.measurements[:20], ros1=True)
    extra = [(fx.JOINT_TOPIC, t, typ, m) for topic, t, typ, m in msgs if topic == "/joint_states"]
    path = fx.write(None, tmp_path / "two", "bag", messages=sorted(msgs + extra, key=lambda x: x[1]))
    result = invoke("fit", path)
    assert result.exit_code == 2
    line = result.stderr.strip()
    assert "\n" not in line and "several sensor_msgs/msg/JointState topics" in line
    assert "/joint_states (40 messages)" in line and fx.JOINT_TOPIC in line and line.endswith("with --joint-topic")
    described = strict_json(invoke("info", path, "--format", "json").stdout)
    assert described["problem"].endswith("choose one with --joint-topic") and described["joint_states"] is None
    chosen = invoke("fit", path, "--joint-topic", fx.JOINT_TOPIC, "--format", "json")
    assert chosen.exit_code == 0 and len(strict_json(chosen.stdout)["iterations"]) == 20
    missing = invoke("fit", path, "--joint-topic", "/nope")
    assert missing.exit_code == 2 and "no topic /nope; found: /joint_states" in missing.stderr
    with pytest.raises(SelectionError) as info:
        open_recording(path, Selection(joint_topic=fx.JOINT_TOPIC, tactile_topic="/joint_states"))
    assert "has type sensor_msgs/msg/JointState" in str(info.value) and info.value.field == "tactile_topic"


def test_a_bag_without_the_topics_names_what_it_has(sample, tmp_path):
    msgs = [m for m in fx.driver_messages(sample.measurements[:5], ros1=True) if m[0] == "/joint_states"]
    path = fx.write(None, tmp_path / "joints", "bag", messages=msgs)
    result = invoke("fit", path)
    assert result.exit_code == 1
    assert result.stderr.strip() == (f"Error: {path}: no schunk_sdh/msg/TactileSensor topic; found: /joint_states "
                                     "(sensor_msgs/msg/JointState, 10 messages)")
    info = invoke("info", path)  # info describes it all the same
    assert info.exit_code == 0 and "samples      none: " in info.stdout and "no schunk_sdh/msg/TactileSensor" in info.stdout
    assert "/joint_states" in info.stdout and "10 msgs" in info.stdout


@pytest.mark.parametrize("command", ["fit", "report", "info"])
def test_a_folder_without_a_bag_names_what_it_holds(tmp_path, command):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "notes.txt").write_text("x")
    (folder / "data.db3").write_bytes(b"")
    result = invoke(command, folder)
    assert result.exit_code == 1
    assert "Traceback" not in result.output
    if command != "report":
        assert result.stderr.strip() == (f"Error: {folder}: a folder but not a rosbag2 bag (no metadata.yaml); "
                                         "it holds data.db3, notes.txt")


def test_a_killed_ros1_recorder_and_a_truncated_bag_are_one_line(fixtures, tmp_path):
    data = fixtures["bag"].read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError) as info:
        read_recording(cut)
    assert str(info.value).startswith(f"{cut}: ") and "\n" not in str(info.value)
    mcap = fixtures["rosbag2-mcap"]
    folder = tmp_path / "bag2"
    shutil.copytree(mcap, folder)
    (inner,) = folder.glob("*.mcap")
    inner.write_bytes(inner.read_bytes()[:-100])
    with pytest.raises(RecordingError, match="truncated"):
        read_recording(folder)
    assert len(read_recording(inner).measurements) > 100  # the mcap library reads what is left


def test_other_publishers_and_effort_messages_on_the_joint_topic_are_skipped(sample, tmp_path):
    """An arm driver sharing /joint_states (its own stamps, delivered with jitter, so that
    they step back in log order) and hand messages of efforts only (legal: empty positions)."""
    ts = fx.typestore(True)
    JS = ts.types[fx.JOINTS_TYPE]
    msgs = fx.driver_messages(sample.measurements[:40], ros1=True)
    plain = fx.write(None, tmp_path / "plain", "bag", messages=msgs)
    rng = np.random.default_rng(3)
    t0, t1 = msgs[0][1], msgs[-1][1]
    extra = []
    for k, t in enumerate(range(t0, t1, 10_000_000)):  # 100 Hz
        stamp = t - 300_000_000 - int(rng.integers(0, 3_000_000))  # on a clock of its own, 0.3 s behind
        extra.append(("/joint_states", t, fx.JOINTS_TYPE,
                      JS(header=fx._header(ts, stamp, True, k), name=["arm_joint_1", "arm_joint_2"],
                         position=np.array([0.1, 0.2]), velocity=np.array([]), effort=np.array([]))))
    for topic, t, typ, m in msgs:
        if topic == "/joint_states" and len(m.name) > 1:  # the hand's efforts alone, just after
            extra.append((topic, t + 500, typ, JS(header=m.header, name=list(m.name), position=np.array([]),
                                                  velocity=np.array([]), effort=np.zeros(len(m.name)))))
    mixed = fx.write(None, tmp_path / "mixed", "bag", messages=sorted(msgs + extra, key=lambda x: x[1]))
    a, b = (invoke("fit", p, "--format", "json") for p in (plain, mixed))
    assert a.exit_code == 0 and b.exit_code == 0, b.output
    assert strict_json(a.stdout)["fingers"] == strict_json(b.stdout)["fingers"]
    assert "40 /joint_states messages of the hand's joints hold no positions and were skipped" in b.stderr
    assert "header stamps run" not in b.stderr  # the arm's clock is not the hand's
    info = strict_json(invoke("info", mixed, "--format", "json").stdout)
    assert info["joint_states"]["other_publishers"] == len(extra) - 40


def _restamped(msgs, ts, topic_kind, shift_ns=None):
    """``msgs`` with the header stamps of one kind of message (``"joints"`` or ``"tactile"``)
    set to 0 (``shift_ns`` None) or moved by ``shift_ns``."""
    import dataclasses

    out = []
    for topic, t, typ, m in msgs:
        if (typ == fx.JOINTS_TYPE) == (topic_kind == "joints"):
            old = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
            m = dataclasses.replace(m, header=fx._header(ts, 0 if shift_ns is None else old + shift_ns, True))
        out.append((topic, t, typ, m))
    return out


@pytest.mark.parametrize("kinds", [("joints",), ("tactile",), ("joints", "tactile")])
def test_header_stamps_left_at_zero_are_replaced_by_the_log_times(sample, tmp_path, kinds):
    ts = fx.typestore(True)
    msgs = fx.driver_messages(sample.measurements[:40], ros1=True)
    plain = fx.write(None, tmp_path / "plain", "bag", messages=msgs)
    for kind in kinds:
        msgs = _restamped(msgs, ts, kind)
    zero = fx.write(None, tmp_path / "zero", "bag", messages=msgs)
    a, b = (invoke("fit", p, "--format", "json") for p in (plain, zero))
    assert b.exit_code == 0, b.output
    assert len(strict_json(b.stdout)["iterations"]) == 40
    assert strict_json(a.stdout)["fingers"] == strict_json(b.stdout)["fingers"]
    if "joints" in kinds:
        assert ("80 of 80 /joint_states messages of the hand have no header stamp (0): the topic is read by its "
                "log times") in b.stderr
    if "tactile" in kinds:
        assert "79 of 79 tactile frames have no header stamp (0): the topic is read by its log times" in b.stderr


def test_messages_stamped_0_before_a_simulated_clock_runs_are_dropped(sample, tmp_path):
    """ROS 2 with use_sim_time: what is published before /clock is stamped 0 but logged on the
    wall clock, far from the simulated stamps that follow."""
    import dataclasses

    ts = fx.typestore(False)
    wall = 1_700_000_000 * 10**9
    msgs = []
    for topic, t, typ, m in fx.driver_messages(sample.measurements[:40], ros1=False):
        early = t < sample.measurements[3].stamp_ns  # the first three samples, before the clock
        if early:
            m = dataclasses.replace(m, header=fx._header(ts, 0, False))
        msgs.append((topic, t + wall, typ, m))
    path = fx.write(None, tmp_path / "simtime", "rosbag2-mcap", messages=msgs)
    result = invoke("fit", path, "--format", "json")
    assert result.exit_code == 0, result.output
    assert len(strict_json(result.stdout)["iterations"]) == 37
    assert "6 of 80 /joint_states messages of the hand are stamped 0 among stamped ones and were dropped" in result.stderr
    assert "tactile frames are stamped 0 among stamped ones and were dropped" in result.stderr
    assert "header stamps run" not in result.stderr  # the clocks agree once they are set


def test_tactile_stamps_on_another_clock_are_warned_about(sample, tmp_path):
    ts = fx.typestore(True)
    msgs = _restamped(fx.driver_messages(sample.measurements[:40], ros1=True), ts, "tactile", -4 * 10**9)
    path = fx.write(None, tmp_path / "offset", "bag", messages=msgs)
    result = invoke("fit", path)  # no frame within half a period of a joint state: nothing pairs
    assert result.exit_code == 2 and "the tactile frames' header stamps run 4.000 s behind the joint states'" \
        in result.stderr and result.stderr.strip().endswith("pair them so with --stamps log")
    some = fx.write(None, tmp_path / "some", "bag", messages=_restamped(
        fx.driver_messages(sample.measurements[:40], ros1=True), ts, "tactile", -10**9))
    warned = invoke("fit", some)  # some pairs, on the wrong frames: a warning
    assert "header stamps run 1.000 s behind" in warned.stderr and "(use --stamps log)" in warned.stderr
    plain = fx.write(None, tmp_path / "plain", "bag", messages=fx.driver_messages(sample.measurements[:40], ros1=True))
    assert "header stamps run" not in invoke("fit", plain).stderr
    # paired by their log times, the frames meet their joint states again
    by_log = invoke("fit", path, "--stamps", "log", "--format", "json")
    assert by_log.exit_code == 0 and "header stamps run" not in by_log.stderr
    expected = strict_json(invoke("fit", plain, "--stamps", "log", "--format", "json").stdout)
    assert strict_json(by_log.stdout)["fingers"] == expected["fingers"]
    assert len(strict_json(by_log.stdout)["iterations"]) == 40
    config = tmp_path / "hand.toml"
    config.write_text('stamps = "log"\n')
    assert strict_json(invoke("fit", path, "--config", config, "--format", "json").stdout)["fingers"] == expected["fingers"]
    config.write_text('stamps = "wall"\n')
    bad = invoke("fit", path, "--config", config)
    assert bad.exit_code == 2 and "hand.toml: stamps: expected 'header' or 'log'" in bad.stderr


def test_a_chosen_topic_of_the_drivers_type_under_another_name_is_read(sample, tmp_path):
    """A site's copy of the driver's message in a package of its own: the same fields."""
    from rosbags.typesys import get_types_from_msg

    from tactile_cli.recording.rosmsgs import ROS1_MSG

    ts = fx.typestore(True)
    ts.register({**get_types_from_msg(ROS1_MSG["schunk_sdh/msg/TactileMatrix"], "my_sdh/msg/TactileMatrix"),
                 **get_types_from_msg(ROS1_MSG["schunk_sdh/msg/TactileSensor"].replace("schunk_sdh/", "my_sdh/"),
                                      "my_sdh/msg/TactileSensor")})
    TM, TS = ts.types["my_sdh/msg/TactileMatrix"], ts.types["my_sdh/msg/TactileSensor"]
    msgs = []
    for topic, t, typ, m in fx.driver_messages(sample.measurements[:20], ros1=True):
        if typ == fx.TACTILE_TYPE:
            typ, m = "my_sdh/msg/TactileSensor", TS(header=m.header, tactile_matrix=[
                TM(matrix_id=x.matrix_id, cells_x=x.cells_x, cells_y=x.cells_y, tactile_array=x.tactile_array)
                for x in m.tactile_matrix])
        msgs.append((topic, t, typ, m))
    path = tmp_path / "mine.bag"
    from rosbags.rosbag1 import Writer as Writer1

    with Writer1(path) as w:
        conns = {}
        for topic, t, typ, m in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            w.write(conns[topic], t, ts.serialize_ros1(m, typ))
    unchosen = invoke("fit", path)  # the same fields under another name: said, with the option that reads it
    assert unchosen.exit_code == 2 and "no schunk_sdh/msg/TactileSensor topic" in unchosen.stderr
    assert "(my_sdh/msg/TactileSensor) has the same fields under another name" in unchosen.stderr
    assert unchosen.stderr.strip().endswith("with --tactile-topic /sdh_controller/sdh_node/tactile_data")
    wrong = invoke("fit", path, "--tactile-topic", "/joint_states")  # the option given: not advised again
    assert wrong.exit_code == 2 and wrong.stderr.strip().endswith("expected schunk_sdh/msg/TactileSensor")
    chosen = invoke("fit", path, "--tactile-topic", fx.TACTILE_TOPIC, "--format", "json")
    assert chosen.exit_code == 0, chosen.output
    assert len(strict_json(chosen.stdout)["iterations"]) == 20
    assert "has type my_sdh/msg/TactileSensor, read as schunk_sdh/msg/TactileSensor (the same fields)" in chosen.stderr
    plain = fx.write(None, tmp_path / "plain", "bag", messages=fx.driver_messages(sample.measurements[:20], ros1=True))
    assert strict_json(chosen.stdout)["fingers"] == strict_json(invoke("fit", plain, "--format", "json").stdout)["fingers"]


_IDL_TACTILE = "\n".join([
    "=" * 80, "IDL: schunk_sdh/msg/TactileSensor",
    "// generated from rosidl_adapter/resource/msg.idl.em", '#include "schunk_sdh/msg/TactileMatrix.idl"',
    '#include "std_msgs/msg/Header.idl"', "",
    "module schunk_sdh { module msg { struct TactileSensor {",
    "  std_msgs::msg::Header header; sequence<schunk_sdh::msg::TactileMatrix> tactile_matrix; }; }; };",
    "=" * 80, "IDL: schunk_sdh/msg/TactileMatrix",
    "module schunk_sdh { module msg { struct TactileMatrix {",
    "  uint32 matrix_id; int16 cells_x; int16 cells_y; sequence<int16> tactile_array; }; }; };",
    "=" * 80, "IDL: std_msgs/msg/Header",
    "module std_msgs { module msg { struct Header { builtin_interfaces::msg::Time stamp; string frame_id; }; }; };",
    "=" * 80, "IDL: builtin_interfaces/msg/Time",
    "module builtin_interfaces { module msg { struct Time { int32 sec; uint32 nanosec; }; }; };", ""])


def test_a_standalone_mcap_with_idl_schemas_is_read(sample, tmp_path):
    """rosbag2 gives the schemas of IDL-defined types as ``ros2idl``: IDL modules, not .msg text."""
    from mcap.writer import Writer as McapWriter

    ts = fx.typestore(False)
    msgs = fx.driver_messages(sample.measurements[:20], ros1=False)
    path = tmp_path / "idl.mcap"
    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start(profile="ros2", library="tests")
        channels = {}
        for topic, t, typ, m in msgs:
            if topic not in channels:
                if typ == fx.TACTILE_TYPE:
                    sid = w.register_schema(name=typ, encoding="ros2idl", data=_IDL_TACTILE.encode())
                else:
                    text, _ = ts.generate_msgdef(typ, ros_version=2)
                    sid = w.register_schema(name=typ, encoding="ros2msg", data=text.encode())
                channels[topic] = w.register_channel(topic, "cdr", sid)
            w.add_message(channels[topic], log_time=t, publish_time=t, data=bytes(ts.serialize_cdr(m, typ)))
        w.finish()
    idl = invoke("fit", path, "--format", "json")
    assert idl.exit_code == 0, idl.output
    plain = fx.write(None, tmp_path / "plain", "mcap-cdr", messages=msgs)
    assert strict_json(idl.stdout)["fingers"] == strict_json(invoke("fit", plain, "--format", "json").stdout)["fingers"]


def test_a_file_compressed_rosbag2_and_a_renamed_storage_file(sample, tmp_path):
    from rosbags.rosbag2 import CompressionFormat, CompressionMode
    from rosbags.rosbag2 import Writer as Writer2

    msgs = fx.driver_messages(sample.measurements[:10], ros1=False)
    ts = fx.typestore(False)
    folder = tmp_path / "zstd"
    w = Writer2(folder, version=9, storage_plugin=fx.StoragePlugin.SQLITE3)
    w.set_compression(CompressionMode.FILE, CompressionFormat.ZSTD)
    with w:
        fx._write_all(w, msgs, ts, ts.serialize_cdr)
    assert any(f.name.endswith(".db3.zstd") for f in folder.iterdir())
    info = strict_json(invoke("info", folder, "--format", "json").stdout)
    assert info["container"] == "rosbag2 (sqlite3)"
    plain = fx.write(None, tmp_path / "plain", "rosbag2-sqlite3", messages=msgs)
    (db3,) = plain.glob("*.db3")
    renamed = tmp_path / "copy.sqlite"
    shutil.copy(db3, renamed)
    result = invoke("fit", renamed)
    assert result.exit_code == 1
    assert "an SQLite file: a rosbag2 storage file must be named *.db3 to be read" in result.stderr


def test_a_storage_file_the_bags_metadata_does_not_list_is_said(sample, tmp_path):
    """rosbags reads the files metadata.yaml lists: one more in the folder is the rest of a run unread."""
    first = fx.write(sample.measurements[:200], tmp_path / "run", "rosbag2-mcap")
    second = fx.write(sample.measurements[200:], tmp_path / "rest", "rosbag2-mcap")
    (storage,) = [f for f in second.iterdir() if f.suffix == ".mcap"]
    shutil.copy(storage, first / "run_1.mcap")
    rec = read_recording(first, topics="measurements")
    assert len(rec.measurements) == 200
    assert ("1 storage file in the folder is not listed in its metadata.yaml and not read: run_1.mcap (a recorder "
            "that did not finish its metadata? the run may hold more than is read)") in rec.warnings
    for command in ("info", "fit", "report"):
        result = invoke(command, first)
        assert result.exit_code == 0 and "run_1.mcap" in result.stderr, (command, result.stderr)
    assert not [w for w in read_recording(second, topics="measurements").warnings if "not listed" in w]


def test_a_joint_value_far_out_is_written_with_an_exponent_not_300_digits(sample, tmp_path):
    msgs = fx.driver_messages(sample.measurements[:40], ros1=False)
    for topic, _, _, msg in msgs:
        if topic == "/joint_states" and len(msg.name) == 7:
            msg.position[0] = 1e300  # the knuckle
    path = fx.write(None, tmp_path / "knuckle", "mcap-cdr", messages=msgs)
    warnings = read_recording(path, topics="measurements").warnings
    (line,) = [w for w in warnings if "sdh_knuckle_joint" in w]
    assert line.startswith("sdh_knuckle_joint is up to 5.73e+301 deg away from 90 deg") and len(line) < 200
    result = invoke("fit", path)
    assert result.exit_code == 0 and max(map(len, result.stderr.splitlines())) < 400


def test_table_numbers_take_an_exponent_when_huge():
    from tactile_cli.views.formats import fmt
    from tactile_cli.recording.wording import number

    assert fmt(1e300, "11.2f") == "     1e+300" and fmt(2.5, "11.2f") == "       2.50"
    assert fmt(None, "8.1f") == "       -" and number(-3e10) == "-3e+10" and number(12.345, 2) == "12.35"
