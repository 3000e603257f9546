"""/tf on the wire: the tf2_msgs package that scripts/build_tf2_msgs.py builds at set-up (rosidl generators of the
installed ROS 2 wheels), and the node (ros2_node/node.py) publishing its transform with it over Fast DDS.

Skipped, with the reason, where tf2_msgs is not importable (the node then logs /tf to its MCAP file only;
scripts/setup.sh says so in its last lines). ROS domain 76, localhost-only discovery; the node test waits for the
matched /tf publisher before it judges anything.
"""

import json
import math
import os
import pathlib
import signal
import subprocess
import sys

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # before rclpy initialises its middleware

try:
    from tf2_msgs.msg import TFMessage
except ImportError as exc:
    pytest.skip(f"tf2_msgs is not importable ({exc}): scripts/setup.sh builds it with scripts/build_tf2_msgs.py; "
                f"without it the node logs /tf to the MCAP file only", allow_module_level=True)

from geometry_msgs.msg import PoseStamped, TransformStamped
from rclpy.serialization import deserialize_message, serialize_message

from ros2_node.mcap_log import read_log
from ros2_node.msgdefs import schema_text, serializer
from tests.ros_peer import RosPeer, kill_and_close

DOMAIN = 76
RATE = 50.0
STARTUP_S = 120.0  # a node process loading its table and fitting the memory: ~10 s quiet, 30-40 s on a busy machine
NODE = os.path.join(os.path.dirname(sys.executable), "ship-motion-node")
# The RIHS01 type hash of tf2_msgs/msg/TFMessage in ROS 2 Jazzy (ros2/geometry2): the hash Jazzy nodes announce for
# /tf on the graph (e.g. in rmw_zenoh liveliness tokens "%tf/tf2_msgs::msg::dds_::TFMessage_/RIHS01_e369...").
JAZZY_TFMESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


def _transform(i, frame="odom", child="base_link"):
    t = TransformStamped()
    t.header.stamp.sec, t.header.stamp.nanosec = 1_700_000_000 + i, 999_999_999 - 13 * i
    t.header.frame_id, t.child_frame_id = frame, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = 0.1 * i + 1e-17, -3.0 * i, 1e300
    t.transform.rotation.x, t.transform.rotation.y = -0.0, 2.0 ** -1074        # signed zero, the smallest subnormal
    t.transform.rotation.z, t.transform.rotation.w = 0.6, 0.8
    return t


def test_built_type_has_jazzys_type_hash_and_encodes_as_the_schema_says():
    from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic

    share = pathlib.Path(sys.prefix) / "share" / "tf2_msgs" / "msg"
    description = json.loads((share / "TFMessage.json").read_text())
    hashes = {h["type_name"]: h["hash_string"] for h in description["type_hashes"]}
    assert hashes["tf2_msgs/msg/TFMessage"] == JAZZY_TFMESSAGE_HASH
    # CDR from the compiled Fast DDS type support against mcap_ros2's encoder and decoder, built independently from
    # the .msg schema text, for no transform, one and three (strings of different lengths shift the alignment): the
    # same length and each side decodes the other's bytes to the same fields. (Not byte for byte: Fast CDR leaves
    # alignment padding unwritten, mcap_ros2 writes zeros; the wheels' own geometry_msgs do the same.)
    name = "tf2_msgs/msg/TFMessage"
    encode = serialize_dynamic(name, schema_text(name))[name]
    decode = generate_dynamic(name, schema_text(name))[name]
    for transforms in ([], [_transform(1)], [_transform(2), _transform(3, "map", "b"), _transform(4, "", "odom_x")]):
        wire, reference = serialize_message(TFMessage(transforms=transforms)), encode({"transforms": transforms})
        assert len(wire) == len(reference)
        expected = [_fields(t) for t in transforms]
        assert [_fields(t) for t in decode(wire).transforms] == expected
        assert [_fields(t) for t in deserialize_message(reference, TFMessage).transforms] == expected
        logged = serializer(name)({"transforms": transforms})  # the node's MCAP encoder (rclpy's here), from a dict
        assert [_fields(t) for t in deserialize_message(logged, TFMessage).transforms] == expected


def _fields(t):
    """Every field of a TransformStamped (rclpy or mcap_ros2 decoded), the sign of zeros included."""
    tr, q = t.transform.translation, t.transform.rotation
    values = (tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w)
    return (t.header.stamp.sec, t.header.stamp.nanosec, t.header.frame_id, t.child_frame_id, values,
            tuple(math.copysign(1.0, v) for v in values))


class TfListener(RosPeer):
    """A test-side node in its own context and domain, spun in a background thread: /tf and ~/pose by stamp."""

    def __init__(self, domain):
        super().__init__(domain, "test_tf_listener")
        self.tf, self.pose = [], {}
        self.tf_sub = self.node.create_subscription(TFMessage, "/tf", self._on_tf, 1000)
        self.node.create_subscription(PoseStamped, "/ship_motion/pose", self._on_pose, 1000)
        self.spin()

    def _on_tf(self, m):
        with self.lock:
            self.tf.append(m)

    def _on_pose(self, m):
        with self.lock:
            self.pose[(m.header.stamp.sec, m.header.stamp.nanosec)] = m


def test_node_publishes_tf_on_the_wire_equal_to_its_pose(small_table_path, tmp_path):
    mcap = tmp_path / "tf.mcap"
    args = [NODE, "--ros-args", "-p", f"tables:={small_table_path}", "-p", f"rate_hz:={RATE}",
            "-p", f"mcap_path:={mcap}", "-p", "waves.kind:=regular", "-p", "waves.amplitude:=1.0",
            "-p", "waves.period:=8.0", "-p", "waves.direction_deg:=240.0", "-p", "waves.ramp_s:=1.0"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    err = open(tmp_path / "node.stderr", "w+")
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=err, cwd=str(tmp_path))
    lis = TfListener(DOMAIN)
    try:
        lis.wait_for(lambda: lis.tf_sub.get_publisher_count() > 0 and lis.tf, STARTUP_S,
                     "the node's /tf publisher and a first /tf message")
        # the graph names a publisher's node once the node's own discovery data has arrived, which may come after
        # its endpoints ('_NODE_NAME_UNKNOWN_' until then)
        lis.wait_for(lambda: any(i.node_name == "ship_motion" for i in lis.node.get_publishers_info_by_topic("/tf")),
                     10.0, "the /tf publisher's node name in the ROS graph")
        info = lis.node.get_publishers_info_by_topic("/tf")
        # 3 s of the wave response (ramp 1 s) at 50 Hz: both topics carry every tick of the publishing grid
        lis.wait_for(lambda: len(lis.tf) > 150 and len(lis.pose) > 150, 30.0, "150 /tf and pose messages")
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=20.0)
    finally:
        kill_and_close(proc, lis)
    err.seek(0)
    stderr = err.read()
    assert rc == 0, stderr
    assert "tf2_msgs not installed" not in stderr
    assert [(i.node_name, i.topic_type) for i in info] == [("ship_motion", "tf2_msgs/msg/TFMessage")]
    assert str(info[0].topic_type_hash) == JAZZY_TFMESSAGE_HASH

    with lis.lock:
        tf_msgs, poses = list(lis.tf), dict(lis.pose)
    by_stamp = {}
    for m in tf_msgs:
        assert len(m.transforms) == 1
        (t,) = m.transforms
        # REP 105: the world-fixed odom frame (ENU, REP 103) is the parent of the ship's body frame base_link (FLU)
        assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
        by_stamp[(t.header.stamp.sec, t.header.stamp.nanosec)] = t.transform
    common = sorted(set(by_stamp) & set(poses))
    assert len(common) > 150
    # every /tf stamp inside the observed pose window has its pose (none lost or shifted to another tick)
    inside = [s for s in by_stamp if common[0] <= s <= common[-1]]
    assert len(inside) == len(common)
    moving = set()
    for s in common:
        tr, p = by_stamp[s], poses[s].pose
        # the same float64 values: CDR carries them losslessly, so exact equality
        assert (tr.translation.x, tr.translation.y, tr.translation.z) == (p.position.x, p.position.y, p.position.z)
        assert (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w) == (
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
        moving.add((round(p.position.z, 9), round(p.orientation.x, 9)))
    assert len(moving) > 100  # heave and roll change from tick to tick: the comparison is not of constants

    # the MCAP log holds the same transforms under the same type (rclpy's serialisation on this path)
    log = read_log(str(mcap), topics=["/tf"])
    assert log.topics["/tf"] == "tf2_msgs/msg/TFMessage"
    logged = {(m.decoded.transforms[0].header.stamp.sec, m.decoded.transforms[0].header.stamp.nanosec):
              m.decoded.transforms[0].transform for m in log.of("/tf")}
    for s in common:
        assert logged[s].translation.x == by_stamp[s].translation.x
        assert logged[s].rotation.w == by_stamp[s].rotation.w
