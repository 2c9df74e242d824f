"""Writes tests/data/two_robots.mcap with the official ROS 2 MCAP tooling (PyPI
`mcap-ros2-support` 0.6.0, zstd chunks), and tests/data/two_robots_log.csv, the same samples as a
timestamped CSV log.

Two robots publish sensor_msgs/msg/JointState: A (the UR5e of example_readings.csv) on
/robot_a/joint_states at 125 Hz with its joint names prefixed `left_` (as a driver's
tf_prefix does), B (the KR 6 with the gripper) on /robot_b/joint_states at 50 Hz with the
URDF's names and its finger joint. They move between the 12 clasps of example_readings.csv
(1.0 s, a smooth ramp), stand 0.8 s at each with the gripper closed (finger at 0.025 m) and
1e-6 rad of noise, and once pause 0.8 s with the gripper open (not a clasp).

    pip install mcap-ros2-support==0.6.0 && python3 tests/data/make_bag.py

With `--noisy` it writes tests/data/noisy_robots.mcap instead: A at 500 Hz prefixed
`robot_a/`, B at 30 Hz prefixed `kr6_`, 1e-4 rad of noise on every sample (moving or not, the
finger included at 1e-5 m), the first 8 clasps only, 0.6 s still each, and the open pause;
no log.
"""
import csv
import math
import random
import sys

NOISY = "--noisy" in sys.argv[1:]

from mcap_ros2.writer import Writer

MSGDEF = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

rows = list(csv.reader(open("tests/data/example_readings.csv")))
header, clasps = rows[0], [[float(v) for v in r[1:]] for r in rows[1:]]
if NOISY:
    clasps = clasps[:8]
HOLD = 0.6 if NOISY else 0.8
a_names = [h[2:] for h in header[1:] if h.startswith("a.")]
b_names = [h[2:] for h in header[1:] if h.startswith("b.")]
na = len(a_names)
home = [0.0] * len(clasps[0])

# the schedule: (start, end, from, to, gripper closed)
plan, t, prev = [], 1.0, home
for k, q in enumerate(clasps):
    plan.append((t, t + 1.0, prev, q, False))
    plan.append((t + 1.0, t + 1.0 + HOLD, q, q, True))
    t, prev = t + 1.0 + HOLD, q
    if k == 5:  # a pause with the gripper open: not a clasp
        plan.append((t, t + 0.8, q, q, False))
        t += 0.8
plan.append((t, t + 1.0, prev, home, False))
end = t + 1.0

def state(time):
    for t0, t1, q0, q1, closed in plan:
        if t0 <= time < t1:
            s = (time - t0) / (t1 - t0)
            s = 0.5 - 0.5 * math.cos(math.pi * s)
            return [a + (b - a) * s for a, b in zip(q0, q1)], closed, q0 == q1
    return home, False, True

random.seed(2011)
samples = []  # (time ns, robot, names, positions)
if NOISY:
    robots = (("a", 500, ["robot_a/" + n for n in a_names], 0), ("b", 30, ["kr6_" + n for n in b_names + ["finger_1_joint"]], na))
    sd, finger_sd = 1e-4, 1e-5
else:
    robots = (("a", 125, ["left_" + n for n in a_names], 0), ("b", 50, b_names + ["finger_1_joint"], na))
    sd, finger_sd = 1e-6, 0.0
for robot, rate, names, off in robots:
    for i in range(int(end * rate)):
        t_ns = int(round(i * 1e9 / rate)) + (0 if robot == "a" else 3_000_000)
        q, closed, still = state(t_ns * 1e-9)
        vals = [v + (random.gauss(0, sd) if still or NOISY else 0.0) for v in q[off:off + (na if robot == "a" else len(b_names))]]
        if robot == "b":
            vals.append((0.025 if closed else 0.012) + (random.gauss(0, finger_sd) if NOISY else 0.0))
        samples.append((t_ns, robot, names, vals))
samples.sort(key=lambda s: (s[0], s[1]))

with open("tests/data/noisy_robots.mcap" if NOISY else "tests/data/two_robots.mcap", "wb") as f:
    w = Writer(f)
    schema = w.register_msgdef("sensor_msgs/msg/JointState", MSGDEF)
    for t_ns, robot, names, vals in samples:
        msg = {
            "header": {"stamp": {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}, "frame_id": ""},
            "name": names,
            "position": vals,
            "velocity": [],
            "effort": [],
        }
        w.write_message(f"/robot_{robot}/joint_states", schema, msg, log_time=t_ns, publish_time=t_ns)
    w.finish()

if NOISY:
    sys.exit(0)

# the same samples as a log: one row per sample, the other robot's columns empty (two
# controllers at their own rates, merged as an exporter does)
with open("tests/data/two_robots_log.csv", "w", newline="") as f:
    out = csv.writer(f, lineterminator="\n")
    out.writerow(["t"] + ["a." + n for n in a_names] + ["b." + n for n in b_names] + ["b.finger_1_joint"])
    nb = len(b_names) + 1
    for t_ns, robot, names, vals in samples:
        cells = [repr(v) for v in vals]
        row = cells + [""] * nb if robot == "a" else [""] * na + cells
        out.writerow([repr(t_ns * 1e-9)] + row)
