"""MCAP logging without a ROS graph (ros2_node/mcap_log.py, ros2_node/msgdefs.py): schemas with dependencies, real
CDR from rclpy, files readable by the plain `mcap` reader with the mcap_ros2 decoder, crash-truncated files."""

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
