#!/usr/bin/python3
"""Writes one excitation bag per jaw task: data/jaw/tasks/<task>.yaml -> data/bags/jaw_<task>.bag.

Each bag holds the task's excitation programme on /jaw/muscle_excitation (std_msgs/Float64MultiArray, the
layout the `jaw` node reads): layout.dim[0].label is the comma-separated list of the task's excitation
names (muscles, bilateral pairs or groups, in the task file's order: later names override earlier ones),
dim[0].size = dim[0].stride = their count, data = their values. The piecewise-linear timelines are sampled
at 100 Hz from t = 0 to the task duration (values held outside the knots, as tessera::muscle::Timeline).
Bag time starts at 1 s (bag stamps must be > 0).
Run with Debian's python (it has rosbag): /usr/bin/python3 data/jaw/make_bags.py
"""
import glob
import os

import rosbag
import rospy
import yaml
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

HERE = os.path.dirname(os.path.abspath(__file__))
RATE_HZ = 100.0
T0 = 1.0


def timeline_at(knots, t):
    """Piecewise-linear value of the flat knot list [t0, e0, t1, e1, ...] at t, held outside."""
    ts, es = knots[0::2], knots[1::2]
    if t <= ts[0]:
        return es[0]
    for i in range(1, len(ts)):
        if t <= ts[i]:
            span = ts[i] - ts[i - 1]
            return es[i] if span <= 0 else es[i - 1] + (es[i] - es[i - 1]) * (t - ts[i - 1]) / span
    return es[-1]


def write_bag(task_file, out_dir):
    with open(task_file) as f:
        task = yaml.safe_load(f)
    names = list(task["excitation"].keys())
    steps = int(round(task["duration_s"] * RATE_HZ))
    path = os.path.join(out_dir, "jaw_%s.bag" % task["task"])
    with rosbag.Bag(path, "w") as bag:
        for k in range(steps + 1):
            t = k / RATE_HZ
            msg = Float64MultiArray()
            msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names), stride=len(names))]
            msg.data = [timeline_at(task["excitation"][n], t) for n in names]
            bag.write("/jaw/muscle_excitation", msg, rospy.Time.from_sec(T0 + t))
    return path, steps + 1


if __name__ == "__main__":
    out_dir = os.path.join(HERE, "..", "bags")
    for task_file in sorted(glob.glob(os.path.join(HERE, "tasks", "*.yaml"))):
        path, n = write_bag(task_file, out_dir)
        print("wrote %s (%d messages)" % (os.path.relpath(path), n))
