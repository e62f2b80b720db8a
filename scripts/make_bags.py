#!/usr/bin/python3
"""Writes the tool-motion bags in data/bags/ (run with Debian's /usr/bin/python3, which has rosbag).

  probe_press.bag  6 s at 100 Hz on /tessera/probe/pose_cmd: the sphere probe starts 5 mm above the
                   soft block's top face (z = 0.02 m), presses 4 mm into its centre, slides 10 mm
                   along +x, and retracts. Used by the demo (scripts/tessera demo).
  probe_tiny.bag   3 poses: the probe pressed 2 mm into the block centre; used by the rostest.
The motion is smooth (cosine ramps) so that the penalty contact's damping sees bounded velocities.
"""
import math
import os
import sys

import rosbag
import rospy
from geometry_msgs.msg import PoseStamped

TOPIC = "/tessera/probe/pose_cmd"
TOP_Z_M = 0.02       # top face of data/meshes/soft_block.msh
RADIUS_M = 0.005     # probe radius in data/scenes/tissue_probe.yaml
CENTRE = (0.02, 0.02)


def pose(t, x, y, z):
    m = PoseStamped()
    m.header.stamp = rospy.Time.from_sec(t)
    m.header.frame_id = "world"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
    m.pose.orientation.w = 1.0
    return m


def ramp(t, t0, t1):
    """0 before t0, 1 after t1, cosine in between."""
    if t <= t0:
        return 0.0
    if t >= t1:
        return 1.0
    return 0.5 - 0.5 * math.cos(math.pi * (t - t0) / (t1 - t0))


def press_motion(t):
    z_free = TOP_Z_M + RADIUS_M + 0.005
    z_pressed = TOP_Z_M + RADIUS_M - 0.004
    z = z_free + (z_pressed - z_free) * (ramp(t, 0.5, 2.0) - ramp(t, 4.5, 5.8))
    x = CENTRE[0] - 0.005 + 0.010 * ramp(t, 2.3, 4.3)
    return x, CENTRE[1], z


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    t0 = 1.0  # bag time origin (bag stamps must be > 0)
    with rosbag.Bag(os.path.join(out_dir, "probe_press.bag"), "w") as bag:
        for i in range(601):
            t = i / 100.0
            bag.write(TOPIC, pose(t0 + t, *press_motion(t)), rospy.Time.from_sec(t0 + t))
    with rosbag.Bag(os.path.join(out_dir, "probe_tiny.bag"), "w") as bag:
        for i in range(3):
            t = t0 + 0.01 * i
            bag.write(TOPIC, pose(t, CENTRE[0], CENTRE[1], TOP_Z_M + RADIUS_M - 0.002), rospy.Time.from_sec(t))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data", "bags"))
