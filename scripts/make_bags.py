#!/usr/bin/python3
"""Writes the tool-motion bags in data/bags/ (run with Debian's /usr/bin/python3, which has rosbag).

  probe_press.bag  6 s at 100 Hz on /tessera/probe/pose_cmd: the sphere probe starts 5 mm above the
                   soft block's top face (z = 0.02 m), presses 4 mm into its centre, slides 10 mm
                   along +x, and retracts. Used by the demo (scripts/tessera demo).
  probe_tiny.bag   3 poses: the probe pressed 2 mm into the block centre; used by the rostest.
  lap_sweep.bag    8 s at 30 Hz on /tessera/instrument/pose_cmd: the laparoscopic instrument pivoting
                   about the trocar of render::default_lap_scene (pitch ±0.12 rad, yaw ±0.15 rad,
                   insertion 95 ± 12 mm, rolling), for launch/lap_tracking.launch.
  hysteroscope_survey.bag  6 s for launch/hysteroscopy.launch (data/scenes/hysteroscopy.yaml):
                   /tessera/scope/pose_cmd at 100 Hz: the 5 mm scope, its shaft through the open
                   cervical canal (radius 4 mm, z = 0 to 12 mm), enters from the internal os (tip at
                   z = 12 mm) to the cavity centre (z = 36 mm), sweeps ±0.18 rad about the canal's
                   middle (pivot z = 6 mm: the shaft clears the canal wall by 0.36 mm at both ends),
                   advances until its 2.5 mm tip cap presses 1.5 mm into the fundus wall (tip z = 64 mm,
                   inner fundus at 65 mm, first touch at tip z = 62.5 mm) and withdraws;
                   /tessera/fluid/valve_cmd and pump_cmd: outflow shut (fill to 100 mmHg), both open at
                   3 s, pump 80 mmHg at 4 s, both shut and the pump off at 5 s (the cavity then holds
                   its pressure; a pump left on against shut valves only warns at every fluid step).
  hysteroscope_survey_poses.csv  the same scope poses (t_s from the bag's start, position, quaternion),
                   read by test/mesh/scope_path_test.cpp, which checks the path clears the wall.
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


# render::default_lap_scene: trocar pivot and the point its neutral axis aims at (world = camera frame).
LAP_PIVOT = (0.08, -0.06, 0.02)
LAP_AIM = (0.0, 0.0, 0.12)


def lap_tool_pose(t, pitch, yaw, insertion, roll):
    """render::tool_pose: R_world_tool = R_world_trocar R_y(yaw) R_x(pitch) R_z(roll), tip = pivot + insertion d."""
    def unit(v):
        n = math.sqrt(sum(c * c for c in v))
        return [c / n for c in v]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    def matmul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    z = unit([LAP_AIM[i] - LAP_PIVOT[i] for i in range(3)])
    x = unit(cross([0.0, 1.0, 0.0], z))
    y = cross(z, x)
    R_trocar = [[x[i], y[i], z[i]] for i in range(3)]
    cy, sy, cp, sp, cr, sr = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    Ry = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]
    Rx = [[1, 0, 0], [0, cp, -sp], [0, sp, cp]]
    Rz = [[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]]
    R = matmul(R_trocar, matmul(Ry, matmul(Rx, Rz)))
    m = pose(t, *[LAP_PIVOT[i] + insertion * R[i][2] for i in range(3)])
    # Rotation matrix -> quaternion (Shepperd's method, the largest-diagonal branch).
    tr = R[0][0] + R[1][1] + R[2][2]
    if tr > 0:
        w = 0.5 * math.sqrt(1 + tr)
        q = (w, (R[2][1] - R[1][2]) / (4 * w), (R[0][2] - R[2][0]) / (4 * w), (R[1][0] - R[0][1]) / (4 * w))
    else:
        i = max(range(3), key=lambda k: R[k][k])
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(1 + R[i][i] - R[j][j] - R[k][k])
        v = [0.0, 0.0, 0.0]
        v[i], v[j], v[k] = 0.25 * s, (R[j][i] + R[i][j]) / s, (R[k][i] + R[i][k]) / s
        q = ((R[k][j] - R[j][k]) / s, v[0], v[1], v[2])
    o = m.pose.orientation
    o.w, o.x, o.y, o.z = q
    return m


def lap_sweep_motion(t):
    """Pitch, yaw, insertion and roll of the instrument at time t (smooth, incommensurate periods)."""
    return (0.12 * math.sin(2 * math.pi * t / 4.0), 0.15 * math.sin(2 * math.pi * t / 6.0 + 0.5),
            0.095 + 0.012 * math.sin(2 * math.pi * t / 5.0), 0.4 * t)


SCOPE_PIVOT_Z_M = 0.006  # the middle of the cervical canal of data/meshes/uterus_cavity.msh
SCOPE_SWEEP_RAD = 0.18   # shaft (2.5 mm) to canal wall (4 mm) at the canal's ends: 4 cos - 6 sin - 2.5 = 0.36 mm


def scope_pose(t, insertion_m, yaw_rad):
    """Scope tip at pivot + insertion along the axis R_y(yaw) z (the scope pivots about the cervix)."""
    m = pose(t, insertion_m * math.sin(yaw_rad), 0.0, SCOPE_PIVOT_Z_M + insertion_m * math.cos(yaw_rad))
    m.pose.orientation.w, m.pose.orientation.y = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return m


def scope_survey_motion(t):
    """Insertion [m] and yaw [rad] at time t: enter, sweep, touch the fundus, withdraw."""
    insertion = 0.006 + 0.024 * ramp(t, 0.3, 1.8) + 0.028 * (ramp(t, 3.4, 4.6) - ramp(t, 5.0, 5.8))
    yaw = SCOPE_SWEEP_RAD * math.sin(2 * math.pi * (t - 1.8) / 1.5) if 1.8 <= t <= 3.3 else 0.0
    return insertion, yaw


def write_hysteroscope_survey(out_dir, t0=1.0):
    from std_msgs.msg import Float64, Float64MultiArray
    commands = [(0.0, "valve_cmd", [1.0, 0.0]), (0.0, "pump_cmd", 13332.0), (3.0, "valve_cmd", [1.0, 1.0]),
                (4.0, "pump_cmd", 10666.0), (5.0, "valve_cmd", [0.0, 0.0]), (5.0, "pump_cmd", 0.0)]
    with rosbag.Bag(os.path.join(out_dir, "hysteroscope_survey.bag"), "w") as bag, \
            open(os.path.join(out_dir, "hysteroscope_survey_poses.csv"), "w") as csv:
        csv.write("t_s,x_m,y_m,z_m,qw,qx,qy,qz\n")
        for i in range(601):
            t = i / 100.0
            for tc, topic, value in commands:
                if abs(tc - t) < 1e-9:
                    msg = Float64MultiArray(data=value) if topic == "valve_cmd" else Float64(data=value)
                    bag.write("/tessera/fluid/" + topic, msg, rospy.Time.from_sec(t0 + t))
            m = scope_pose(t0 + t, *scope_survey_motion(t))
            bag.write("/tessera/scope/pose_cmd", m, rospy.Time.from_sec(t0 + t))
            p, q = m.pose.position, m.pose.orientation
            csv.write("%.2f,%r,%r,%r,%r,%r,%r,%r\n" % (t, p.x, p.y, p.z, q.w, q.x, q.y, q.z))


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
    with rosbag.Bag(os.path.join(out_dir, "lap_sweep.bag"), "w") as bag:
        for i in range(241):
            t = i / 30.0
            bag.write("/tessera/instrument/pose_cmd", lap_tool_pose(t0 + t, *lap_sweep_motion(t)),
                      rospy.Time.from_sec(t0 + t))
    write_hysteroscope_survey(out_dir, t0)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data", "bags"))
