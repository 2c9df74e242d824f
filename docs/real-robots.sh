#!/usr/bin/env bash
# Writes docs/real-robots.md: the guide from two real robots to a calibration loaded in ROS
# or a controller, every command with its real output, run now. Rerun after changing a
# command's output:
#
#   bash docs/real-robots.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins
export PATH="$CARGO_TARGET_DIR/release:$PATH"
W=out/guide
rm -rf "$W"
mkdir -p "$W"
R="--robot-a robots/ur5e.urdf --tool-a robots/probe.urdf --robot-b robots/kr6r900sixx.urdf --tool-b robots/gripper.urdf"

run() { # the command (a string, run by bash): shown with its output; a failure stops the guide
  printf '```\n$ %s\n' "$1"
  bash -c "$1" 2>&1
  printf '```\n'
}
file() { # a file written above, shown whole
  printf '```%s\n' "$2"
  cat "$1"
  printf '```\n'
}

{
  cat <<'EOF'
# From two real robots to a calibration your cell loads

This guide walks one calibration of two real robots' base frames: check the models against
the pendant, plan the clasps, record them (a ROS 2 bag, a controller's log or the pendant),
turn the recording into readings, calibrate, and load the result in ROS and in the
controllers. Every output below is real, written by `bash docs/real-robots.sh` on the files
in `tests/data/` (a bag written by the official ROS 2 MCAP tooling, `tests/data/make_bag.py`).
Robot A (a UR5e) holds the probe; robot B (a KUKA KR 6 R900 sixx) carries the compliant
gripper that closes on it.

## 1. The models: your URDFs, checked against the pendant

Each robot's point at a clasp is its nominal forward kinematics from its base link to its
tool's centre point. Use the vendor's URDF of each arm (the `ur_description` /
`kuka_robot_descriptions` files) and a tool URDF attached at the arm's `tool0`. Take one pose
on the pendant and compare: the position must agree to the pendant's display. A UR's
controller base frame is its URDF's `base` link, not the root `base_link` (180 degrees about
z apart): calibrate between the frames your controllers use (`--base-a`, `--base-b`).

EOF
  run "handclasp fk --urdf robots/ur5e.urdf --base base --deg --q 0,-90,90,-90,-90,0 | sed -n '1p;9,14p'"
  cat <<'EOF'

## 2. Plan the clasps

Describe the cell once as a scene (`scenes/default.toml` is one: each robot's URDFs, its base
guess within 50 mm and 5 degrees, the box where clasps may happen). `handclasp plan` then
picks the clasp poses for accuracy on the nominal models, checks both robots reach each
with margins and without collision, and says the accuracy to expect:

EOF
  run "handclasp plan scenes/default.toml --count 8 --out $W/plan.csv 2>/dev/null | tail -7"
  cat <<'EOF'

`plan.csv` holds each clasp's joint targets for both robots, in the order to visit them:
teach them as waypoints. (Details: plan.md.)

## 3. Record the clasps

At each planned pose: bring B's open gripper around A's probe, close it, let both robots
stand still for **at least a second** (the readings are the mean over the still window; the
default shortest window is 0.2 s), open, move on. Record both robots' joint states for the
whole session:

```
ros2 bag record -s mcap -o clasps /robot_a/joint_states /robot_b/joint_states
```

The topic names are your drivers'; a gripper whose joint comes on its own topic is fine if
its joint is on B's (a gripper driver usually merges it into the arm's `joint_states`). No
ROS? Any controller log with a time column in seconds and one column per joint does
(`--log FILE.csv --time-column t`, `--units deg` for degrees and millimetres), or note each
clasp's joints from the pendant into the readings CSV of step 4 by hand.

## 4. From the recording to readings

`handclasp readings` finds the clasps: windows of at least `--dwell-s` in which every chain
joint of both robots ranges over at most `--still-rad` (2e-4 rad; `--still-m` for prismatic
joints) — or over ten times its noise where the stream is noisier, estimated per joint and
said — and, with `--gripper`, the gripper joint meets its condition at every sample (so a
pause with the gripper open is no clasp). Joint names are matched to the URDFs; a driver's
common prefix is stripped and said; `--map a.FROM=TO` renames the rest. `--bag` takes the
`.mcap` file or the folder `ros2 bag record` wrote.

EOF
  run "handclasp readings --bag tests/data/two_robots.mcap --topic a=/robot_a/joint_states --topic b=/robot_b/joint_states $R --gripper 'b.finger_1_joint>0.02' --out $W/readings.csv --json $W/found.json"
  cat <<'EOF'

The readings CSV, the file `calibrate` takes (one row per clasp, radians and metres, each
joint named as its URDF names it):

EOF
  run "head -3 $W/readings.csv | cut -c1-150"
  cat <<'EOF'

A noisier stream (here 1e-4 rad of noise on every sample, robot A at 500 Hz, B at 30 Hz,
each driver with its own prefix) is read the same way; the still tolerance follows the noise:

EOF
  run "handclasp readings --bag tests/data/noisy_robots.mcap --topic a=/robot_a/joint_states --topic b=/robot_b/joint_states $R --gripper 'b.kr6_finger_1_joint>0.02' --out $W/noisy.csv 2>&1 | grep -v '^[2-7] '"
  cat <<'EOF'

A topic or joint missing, time going backwards, a bag cut short (a recording that did not
finish), SQLite or ROS 1 storage, and too few clasps are errors naming the cause (exit 2).

## 5. Calibrate

EOF
  run "handclasp calibrate $R --readings $W/readings.csv --emit ros2-launch $W/cal.launch.py --emit urdf-joint $W/joint.urdf --emit yaml $W/cal.yaml --json $W/cal.json | sed -n '1,17p;31,40p'"
  cat <<'EOF'

Read the result as the pose of B's base in A's base (`base_a_from_base_b`). The residuals
are each clasp's disagreement after the fit; the uncertainty is 1 sigma, from the residuals
(or `--sigma-mm`). The last line tests whether the robots' own kinematic errors show: when it
warns, `--identify joint-offsets,link-lengths` fits them from the same clasps ([calibrate.md](calibrate.md),
"Kinematic identification"). A set that cannot determine the answer (too few clasps, all in
a line or a plane, readings in the wrong units) is refused, not answered: see
[refusals.md](refusals.md).

## 6. Load it

**ROS 2.** A launch file publishing the static transform (translation and quaternion, named
arguments: no Euler order to confuse):

EOF
  file "$W/cal.launch.py" python
  cat <<'EOF'

Or a fixed joint for the cell's URDF (`rpy` as URDF reads it, fixed-axis roll, pitch, yaw):

EOF
  file "$W/joint.urdf" xml
  cat <<'EOF'

Or a YAML record with the 1-sigma per axis, for a calibration store or a parameter file:

EOF
  file "$W/cal.yaml" yaml
  cat <<'EOF'

The frames are `--frame-a` (default `base_a`) and `--frame-b` (`base_b`): name them as your
TF tree does, for example `--frame-a left_base --frame-b right_base`.

**Controllers.** `calibrate` prints the same pose for the controllers: ABB (`[[x,y,z],[q1..q4]]`
in mm, quaternion w first, for a `wobjdata` or a base frame), KUKA (`{X,Y,Z,A,B,C}` in mm and
degrees, A about z then B about y then C about x, for `$BASE` or a `BASE_DATA` entry):

EOF
  run "handclasp calibrate $R --readings $W/readings.csv | grep -E '^  (ABB|KUKA):'"
  cat <<'EOF'

The pose is B's base in A's base: enter it where robot A's controller holds robot B's base.
Where B's controller holds A's base instead, enter its inverse (the JSON's
`base_a_from_base_b.matrix`, inverted: the transposed rotation, and minus it times the
translation).
EOF
} > docs/real-robots.md
echo "wrote docs/real-robots.md" >&2
