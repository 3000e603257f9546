"""MCAP logging without a ROS graph (ros2_node/mcap_log.py, ros2_node/msgdefs.py): schemas with dependencies, real
CDR from rclpy, files readable by the plain `mcap` reader with the mcap_ros2 decoder, crash-truncated files."""

import math
import os

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message

from ros2_node.mcap_log import LogError, McapLog, read_log
from ros2_node.msgdefs import SEPARATOR, message_class, schema_text


def test_schema_text_has_every_dependency_once_in_the_rosbag2_layout():
    s = schema_text("nav_msgs/msg/Odometry")
    deps = [line[5:] for line in s.splitlines() if line.startswith("MSG: ")]
    assert sorted(deps) == sorted({"std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance",
                                   "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
                                   "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist",
                                   "geometry_msgs/Vector3"})
    assert s.count(SEPARATOR + "\nMSG: ") == len(deps)
    assert s.startswith("# This represents an estimate of a position and velocity")
    assert message_class("geometry_msgs/msg/TwistStamped").__name__ == "TwistStamped"
    with pytest.raises(FileNotFoundError):
        schema_text("no_such_msgs/msg/Nothing")


def _odom(i):
    m = Odometry()
    m.header.stamp.sec, m.header.frame_id, m.child_frame_id = i, "odom", "base_link"
    m.pose.pose.position.x, m.twist.twist.angular.z = 0.5 * i, -1e-3 * i
    return m


def test_complete_log_reads_with_the_plain_mcap_reader(tmp_path):
    path = str(tmp_path / "a.mcap")
    log = McapLog(path, metadata={"node": "/ship_motion"})
    ch = log.channel("/ship_motion/odom", "nav_msgs/msg/Odometry")
    for i in range(500):
        log.write(ch, serialize_message(_odom(i)), log_time_ns=i * 10**9)
    log.close()
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        assert r.get_summary().statistics.message_count == 500
        got = [(m.log_time, d.pose.pose.position.x, d.child_frame_id) for _, _, m, d in r.iter_decoded_messages()]
    assert got == [(i * 10**9, 0.5 * i, "base_link") for i in range(500)]
    c = read_log(path)
    assert not c.truncated and c.counts == {"/ship_motion/odom": 500}
    assert c.metadata["ship_motion"]["node"] == "/ship_motion"
    assert c.of("/ship_motion/odom")[-1].decoded.twist.twist.angular.z == pytest.approx(-0.499)


def test_a_log_cut_short_keeps_the_flushed_messages(tmp_path):
    path = str(tmp_path / "b.mcap")
    log = McapLog(path, flush_period=3600.0)
    ch = log.channel("/ship_motion/odom", "nav_msgs/msg/Odometry")
    for i in range(300):
        log.write(ch, serialize_message(_odom(i)), log_time_ns=i)
    log.flush()                       # what the node does every 0.5 s
    size = os.path.getsize(path)      # a killed writer leaves this on disk
    for i in range(300, 310):
        log.write(ch, serialize_message(_odom(i)), log_time_ns=i)
    cut = tmp_path / "cut.mcap"
    with open(path, "rb") as f:
        cut.write_bytes(f.read(size))
    log.close()
    c = read_log(str(cut))
    assert c.truncated and c.counts["/ship_motion/odom"] == 300
    assert [m.decoded.header.stamp.sec for m in c.messages] == list(range(300))
    half = tmp_path / "half.mcap"     # a chunk cut in the middle: the earlier chunks survive
    half.write_bytes(cut.read_bytes()[: size - 2000])
    c = read_log(str(half))
    assert c.truncated and 0 < c.counts["/ship_motion/odom"] < 300


def test_missing_and_foreign_files_raise_log_error(tmp_path):
    with pytest.raises(LogError, match="no such file"):
        read_log(str(tmp_path / "none.mcap"))
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(LogError, match="empty"):
        read_log(str(tmp_path / "empty.mcap"))
    (tmp_path / "x.mcap").write_bytes(b"PK\x03\x04 definitely not mcap")
    with pytest.raises(LogError, match="not a readable MCAP"):
        read_log(str(tmp_path / "x.mcap"))


# ------------------------------------------------------------------------------------------- /tf, recovery, export
def _tf(i):
    from geometry_msgs.msg import TransformStamped

    t = TransformStamped()
    t.header.stamp.sec, t.header.stamp.nanosec, t.header.frame_id, t.child_frame_id = i, 7 * i, "odom", "base_link"
    t.transform.translation.x, t.transform.translation.y = 0.1 * i + 1e-17, -3.0 * i
    t.transform.rotation.z, t.transform.rotation.w = math.sin(0.01 * i), math.cos(0.01 * i)
    return t


def _rosbags_messages(path):
    """(topic, log_time, decoded) of every message, read by rosbags (its own msg parser and CDR decoder, types
    from the schemas in the file)."""
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    with AnyReader([Path(path)]) as r:
        return [(c.topic, t, r.deserialize(raw, c.msgtype)) for c, t, raw in r.messages()]


def _write_mixed_log(path, n, flush_every=None, flush_period=3600.0):
    """n odometry + n /tf messages and a few events, log times 10 ms apart; returns the McapLog (open)."""
    from std_msgs.msg import String

    from ros2_node.msgdefs import serializer

    log = McapLog(path, flush_period=flush_period, chunk_size=4096, metadata={"node": "/ship_motion"})
    odom = log.channel("/ship_motion/odom", "nav_msgs/msg/Odometry")
    tf = log.channel("/tf", "tf2_msgs/msg/TFMessage")
    ev = log.channel("/ship_motion/events", "std_msgs/msg/String")
    enc = serializer("tf2_msgs/msg/TFMessage")
    for i in range(n):
        t = 10_000_000 * i
        log.write(odom, serialize_message(_odom(i)), t)
        log.write(tf, enc({"transforms": [_tf(i)]}), t, publish_time_ns=max(t - 1, 0))
        if i % 50 == 0:
            log.write(ev, serialize_message(String(data=f'{{"k": {i}}}')), t)
        if flush_every and i % flush_every == flush_every - 1:
            log.flush()
    return log


def test_tf_schema_reads_with_mcap_ros2_and_rosbags(tmp_path):
    s = schema_text("tf2_msgs/msg/TFMessage")
    assert s.splitlines()[2] == "geometry_msgs/TransformStamped[] transforms"
    deps = [line[5:] for line in s.splitlines() if line.startswith("MSG: ")]
    assert sorted(deps) == sorted({"geometry_msgs/TransformStamped", "std_msgs/Header", "builtin_interfaces/Time",
                                   "geometry_msgs/Transform", "geometry_msgs/Vector3", "geometry_msgs/Quaternion"})
    path = str(tmp_path / "tf.mcap")
    _write_mixed_log(path, 20).close()
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        got = [(ch.topic, d) for _, ch, _, d in r.iter_decoded_messages()]
    tfs = [d for topic, d in got if topic == "/tf"]
    assert len(tfs) == 20
    for i, d in enumerate(tfs):
        (t,) = d.transforms
        ref = _tf(i)
        assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
        assert (t.header.stamp.sec, t.header.stamp.nanosec) == (i, 7 * i)
        assert t.transform.translation.x == ref.transform.translation.x
        assert t.transform.rotation.z == ref.transform.rotation.z and t.transform.rotation.w == ref.transform.rotation.w
    rb = [(topic, m) for topic, _, m in _rosbags_messages(path)]
    rb_tf = [m for topic, m in rb if topic == "/tf"]
    assert len(rb_tf) == 20 and len(rb) == len(got)
    for i, m in enumerate(rb_tf):
        assert m.transforms[0].transform.translation.y == -3.0 * i
        assert m.transforms[0].child_frame_id == "base_link"
    rb_odom = [m for topic, m in rb if topic == "/ship_motion/odom"]
    assert [m.pose.pose.position.x for m in rb_odom] == [0.5 * i for i in range(20)]


def test_log_times_never_decrease_and_existing_files_are_kept(tmp_path):
    path = str(tmp_path / "c.mcap")
    log = McapLog(path)
    ch = log.channel("/a", "std_msgs/msg/String")
    from std_msgs.msg import String

    for t in (5, 9, 7, 12):        # 7: a clock that stepped back
        log.write(ch, serialize_message(String(data=str(t))), t)
    log.close()
    assert log.clamped == 1
    assert [m.log_time for m in read_log(path).messages] == [5, 9, 9, 12]
    with pytest.raises(FileExistsError):
        McapLog(path)
    assert read_log(path).counts == {"/a": 4}      # untouched
    McapLog(path, overwrite=True).close()
    assert read_log(path).counts == {}


@pytest.mark.parametrize("cut", ["at_flush", "mid_chunk"])
def test_recover_log_makes_a_complete_file_both_readers_read(tmp_path, cut):
    from ros2_node.mcap_log import main_recover, recover_log

    path = str(tmp_path / "run.mcap")
    log = _write_mixed_log(path, 350, flush_every=100)
    size = os.path.getsize(path)     # 3 flushes: what a killed writer leaves on disk (+ the cut below)
    log.close()
    data = open(path, "rb").read()
    trunc = tmp_path / "trunc.mcap"
    trunc.write_bytes(data[:size] if cut == "at_flush" else data[:size - 1500])
    before = read_log(str(trunc))
    assert before.truncated and 0 < len(before.messages) < 350 * 2 + 7
    with open(trunc, "rb") as f:      # the standard indexed reader cannot read the truncated file
        with pytest.raises(Exception):
            list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    out = str(tmp_path / "recovered.mcap")
    assert main_recover([str(trunc), out]) == 0
    with open(out, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = r.get_summary()
        assert summary is not None and summary.statistics.message_count == len(before.messages)
        got = [(ch.topic, m.log_time, m.publish_time, m.data) for _, ch, m, _ in r.iter_decoded_messages(
            log_time_order=False)]
    assert got == [(m.topic, m.log_time, m.publish_time, m.data) for m in before.messages]
    times = [t for _, t, _, _ in got]
    assert times == sorted(times)
    rb = _rosbags_messages(out)
    assert [(topic, t) for topic, t, _ in rb] == [(topic, t) for topic, t, _, _ in got]
    after = read_log(out)
    assert not after.truncated and after.metadata["ship_motion"]["node"] == "/ship_motion"
    # refusals: an existing output, the input itself, a file that is not MCAP
    assert main_recover([str(trunc), out]) == 2
    assert main_recover([str(trunc), str(trunc)]) == 2
    (tmp_path / "x.mcap").write_bytes(b"garbage")
    assert main_recover([str(tmp_path / "x.mcap"), str(tmp_path / "y.mcap")]) == 2
    assert not (tmp_path / "y.mcap").exists()
    with pytest.raises(LogError, match="exists"):
        recover_log(str(trunc), out)


def test_export_writes_csv_that_reads_back_exactly_and_a_png(tmp_path):
    import csv

    from ros2_node.export import csv_name, main

    path = str(tmp_path / "e.mcap")
    _write_mixed_log(path, 60).close()
    out = tmp_path / "csv"
    assert main([path, "--out", str(out)]) == 0
    log = read_log(path)
    for topic in log.topics:
        with open(out / csv_name(topic), newline="") as f:
            rows = list(csv.DictReader(f))
        msgs = log.of(topic)
        assert len(rows) == len(msgs)
        for row, m in zip(rows, msgs):
            assert int(row["log_time_ns"]) == m.log_time and int(row["publish_time_ns"]) == m.publish_time
    with open(out / "ship_motion_odom.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len([c for c in rows[0] if c.startswith("pose.covariance.")]) == 36
    for row, m in zip(rows, log.of("/ship_motion/odom")):
        d = m.decoded
        assert float(row["pose.pose.position.x"]) == d.pose.pose.position.x
        assert float(row["twist.twist.angular.z"]) == d.twist.twist.angular.z     # -1e-3 i: full precision
        assert row["child_frame_id"] == "base_link" and int(row["header.stamp.sec"]) == d.header.stamp.sec
    with open(out / "tf.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for row, m in zip(rows, log.of("/tf")):
        t = m.decoded.transforms[0]
        assert float(row["transforms.0.transform.translation.x"]) == t.transform.translation.x   # 0.1 i + 1e-17
        assert float(row["transforms.0.transform.rotation.w"]) == t.transform.rotation.w
    png = (out / "pose_and_waves.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert main([str(tmp_path / "missing.mcap"), "--out", str(out)]) == 2


@pytest.mark.parametrize("rate", ["1e-300", "0", "-1", "nan", "inf", "1e9", "abc"])
def test_replay_refuses_bad_rates_before_anything_else(rate, capsys):
    from ros2_node.replay import main

    with pytest.raises(SystemExit) as exc:
        main(["does_not_matter.mcap", "--rate", rate])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "ship-motion-replay: error:" in err and "--rate" in err and "Traceback" not in err


def test_a_message_that_does_not_decode_is_kept_and_reading_goes_on(tmp_path):
    """The node logs every cmd_velocity received, also malformed bytes: read_log and the export keep going."""
    from ros2_node.export import export_log

    path = str(tmp_path / "bad.mcap")
    log = McapLog(path)
    cmd = log.channel("/ship_motion/cmd_velocity", "geometry_msgs/msg/TwistStamped")
    odom = log.channel("/ship_motion/odom", "nav_msgs/msg/Odometry")
    log.write(odom, serialize_message(_odom(1)), 1)
    log.write(cmd, b"\x00\x01 not CDR", 2)
    log.write(odom, serialize_message(_odom(2)), 3)
    log.close()
    c = read_log(path)
    assert not c.truncated and c.counts == {"/ship_motion/cmd_velocity": 1, "/ship_motion/odom": 2}
    (bad,) = c.of("/ship_motion/cmd_velocity")
    assert bad.decoded is None and bad.decode_error
    r = export_log(path, str(tmp_path / "out"))
    assert open(r["csv"]["/ship_motion/cmd_velocity"]).read().splitlines()[0] == \
        "log_time_ns,publish_time_ns,decode_error"
