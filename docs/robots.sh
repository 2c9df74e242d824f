#!/usr/bin/env bash
# Writes docs/robots.md: your robots in the testbed (vendor URDFs with meshes, package://,
# flanges, 7-joint arms), every output real, run now (a 20-trial campaign: about 30 s on 2
# cores). Rerun after changing what a command prints:
#
#   bash docs/robots.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins
export PATH="$CARGO_TARGET_DIR/release:$PATH"
W=out/robots
rm -rf "$W"
mkdir -p "$W"

run() { # the command (a string, run by bash), shown with its output and exit code
  printf '```\n$ %s\n' "$1"
  set +e
  bash -c "$1" 2>&1
  local code=$?
  set -e
  [ "$code" = 0 ] || printf 'exit %s\n' "$code"
  printf '```\n'
}

{
  cat <<'EOF'
# Your robots in the testbed

The testbed runs the robots a scene names, from their URDFs as vendors and ROS publish them:
collision meshes, `package://` URIs, a flange that is not `tool0`, a controller base frame
that is not the URDF's root, seven joints. `scenes/real_arms.toml` is such a cell: a UR5
(robot A, holding the probe) and a UFACTORY xArm 7 (robot B, 7 joints, carrying the clasp
gripper), both unchanged from the third-party `robots/example-robot-data/` (licence and
source in its `SOURCE.md`). Every output below is real, written by `bash docs/robots.sh`.

## A robot's table

```toml
# where package:// URIs are found: each a package folder, a folder of packages or an install
# prefix (share/PKG), relative to the scene; before AMENT_PREFIX_PATH and ROS_PACKAGE_PATH
package_paths = ["../robots"]

[robots.a]
arm = "../robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
tool = "../robots/probe.urdf"      # attached at the flange
base_link = "base"                 # the controller's base frame (default: the URDF root)
flange_link = "tool0"              # default: tool0 where there is one, else the one moving leaf
tool_mount = { xyz_m = [0.0, 0.0, 0.0], rpy_deg = [0.0, 0.0, 0.0] }   # default: on the flange
collision = "urdf"                 # or "none": no collision shapes on the arm (the tool keeps its own)
tcp_link = "probe_tcp"             # default: the tool's one fixed leaf (a dual tool has two)
tcp_error_mm = [0.0, 0.0, 0.0]     # true TCP minus nominal, TCP frame: a wrongly taught TCP (testbed truth)

# another robot standing in the cell at its home, its collision shapes fixed there (a braked
# robot): touching it fails the clasp, naming it; same keys as a robot's table
[bystanders.ur5e_c]
arm = "../robots/ur5e.urdf"
tool = "../robots/gripper.urdf"
world_from_base = { xyz_m = [0.55, 1.05, 0.0], rpy_deg = [0.0, 0.0, -95.0] }
home_rad = [0.0, -1.5707963, 1.5707963, -1.5707963, -1.5707963, 0.0]
```

A cell of three or more robots, each pair clasping in turn: [cells.md](cells.md).

`fk` and `calibrate` take the same links as flags (`--base`, `--tip`, `--flange`; `--base-a`,
`--flange-a`, ... for `calibrate`); `calibrate --scene` reads them from the scene.

## Collision meshes

Every `<collision>` shape of both robots is simulated and planned with the same geometry
(`src/geometry`): boxes, cylinders, capsules and spheres as they are; an STL, Collada (its
`<unit>` applied, a `Y_UP` file turned Z-up as ROS's viewers do) or Wavefront OBJ mesh as the
**convex hull of its vertices**, the shape a dynamic multibody link carries cheaply in
contact. A vendor's collision meshes are one simplified shell per link; the hull adds the
volume of the link's concavities, which every run reports as the ratio of hull to mesh
volume. For these two arms it is 1.06 to 1.54 (UR5) and 1.18 to 1.76 (xArm 7): the hulls are
conservative by up to three quarters of a link's volume, which the planner's 10 mm clearance
and the clasps' geometry (the tools meet, not the arms) absorb. A convex decomposition would
follow a concave link closer at several hulls per link; no arm here needed it.

A shape that cannot be loaded is an error naming the URDF, the link, the collision's index,
the URI and every place searched (exit 2); nothing is dropped:

EOF
  sed 's#package_paths = \["../robots"\]##; s#"\.\./robots#"../../robots#g' scenes/real_arms.toml > "$W/no_paths.toml"
  run "env -u AMENT_PREFIX_PATH -u ROS_PACKAGE_PATH handclasp run $W/no_paths.toml"
  cat <<'EOF'

`package://PKG/PATH` is resolved as ROS does: the scene's `package_paths` first (each a
package folder named PKG or holding a `package.xml` naming it, a folder holding PKG, or an
install prefix with `share/PKG`), then ROS 2's `AMENT_PREFIX_PATH` (`<prefix>/share/PKG`),
then ROS 1's `ROS_PACKAGE_PATH` (folders crawled for the `package.xml` naming PKG);
`file://PATH` and plain paths relative to the URDF as written. A xacro file (by its content,
whatever its name) is refused with the command that expands it:

EOF
  printf '<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">\n  <xacro:include filename="$(find arm_description)/urdf/arm.xacro"/>\n</robot>\n' > "$W/arm.urdf"
  run "handclasp fk --urdf $W/arm.urdf --q 0"
  cat <<'EOF'

An arm known to stay clear may go without collision shapes (`collision = "none"`); every run
then says so in its first lines, as it says how meshes are simulated:

EOF
  run "handclasp run scenes/real_arms.toml 2>/dev/null | sed -n '1,3p;/^PASS\\|^FAIL/,\$p'"
  cat <<'EOF'

## Seven joints

The xArm 7 is redundant for a clasp's 6-dof pose. IK is damped least squares within the
joint limits, and its null-space preference is the method's own: of the joint changes that
lower the error equally, the smallest, so each solution stays near its seed (the home pose for
a clasp's first solve, the previous waypoint along a path) and makes no null-space motion the
task does not need. A target that a robot cannot reach is named with the robot and why, in
`run` as in `plan`, with what stopped it: IK that did not converge (what is left of
position and orientation), or the joint that ends in its limit margin ("robot B: the far
stand-off pose is within the joint-limit margin (panda_joint2 at -1.732 rad, limits -1.763 to
1.763, margin 0.175)", a Panda placed too far from the clasp box).

The same robots plan and run with designed clasps:

EOF
  run "handclasp run scenes/real_arms.toml --set 'clasps.plan=\"d-optimal\"' 2>/dev/null | grep -E '^(PASS|FAIL|scene)'"
  cat <<'EOF'

## Every seed

A 20-trial campaign of `scenes/real_arms.toml` (seeds drawn by the campaign), every clasp made:

EOF
  run "handclasp stress scenes/real_arms.toml --trials 20 --out $W/campaign 2>/dev/null | sed -n '/^| solver/,\$p'"
  cat <<'EOF'

Wall time against the default cell, and the cost of the meshes, in one run of `cargo bench
--bench scene` on this project's 2-core machine: `scene/default` 1.27 s (5912 steps, 4.7
thousand steps/s), `scene/real_arms` 2.54 s (8035 steps, 3.2 thousand steps/s: the hulls'
contacts and the seventh joint cost 1.5 times a step, and its clasps take 1.4 times the
simulated time), `meshes/real_arms` 52 ms (loading both robots' 15 STL meshes and building
their hulls, once per run for the testbed and once for the planner).

## Recordings

`run --rrd` draws a mesh link by its visual meshes where Rerun shows them all (STL, OBJ,
glTF), else by its collision meshes, and says so once per robot in the recording's log: the
UR5's visual meshes are Collada files not shipped here, so its collision meshes are drawn;
the xArm 7's visual meshes are its STL files.

![scenes/real_arms.toml in the Rerun viewer: the UR5 (left, its collision meshes) and the xArm 7 (its visual meshes) at the first clasp](real_arms_recording.png)

(`handclasp run scenes/real_arms.toml --rrd out/real_arms.rrd`, the viewer headless as the
recordings.md says, the screenshot 15 s after start.)
EOF
} > docs/robots.md
echo "wrote docs/robots.md" >&2
