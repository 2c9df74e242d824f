#!/usr/bin/env bash
# Writes docs/refusals.md: what handclasp refuses instead of answering, each case with the
# command and its real output and exit code, run now. Rerun after changing a message:
#
#   bash docs/refusals.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins
export PATH="$CARGO_TARGET_DIR/release:$PATH"
W=out/refusals
rm -rf "$W"
mkdir -p "$W"
R="--robot-a robots/ur5e.urdf --tool-a robots/probe.urdf --robot-b robots/kr6r900sixx.urdf --tool-b robots/gripper.urdf"

# inputs: the example readings in degrees; four noisy collinear clasp points; the example
# readings cut inside clasp 9's row; a copy of the default scene for the campaign
python3 - <<'EOF'
import math, random
rows = open('tests/data/example_readings.csv').read().splitlines()
out = [rows[0]] + [','.join([r.split(',')[0]] + [repr(math.degrees(float(v))) for v in r.split(',')[1:]]) for r in rows[1:]]
open('out/refusals/degrees.csv', 'w').write('\n'.join(out) + '\n')
text = open('tests/data/example_readings.csv').read()
at = sum(len(l) + 1 for l in text.splitlines()[:9]) + 40
open('out/refusals/cut.csv', 'w').write(text[:at])
random.seed(1)
c, s = math.cos(2.6), math.sin(2.6)
lines = ['clasp,a_x_m,a_y_m,a_z_m,b_x_m,b_y_m,b_z_m']
for k in range(4):
    a = (0.3 + 0.1 * k, 0.1 - 0.05 * k, 0.4 + 0.02 * k)
    x, y, z = a[0] - 1.2, a[1] - 0.15, a[2] - 0.02
    b = (c * x + s * y, -s * x + c * y, z)
    n = lambda v: v + random.gauss(0, 50e-6)
    lines.append(','.join([str(k + 1)] + [repr(n(v)) for v in a + b]))
open('out/refusals/collinear.csv', 'w').write('\n'.join(lines) + '\n')
EOF

block() { # title, then the command (a string, run by bash)
  local title=$1 cmd=$2
  printf '\n## %s\n\n```\n$ %s\n' "$title" "$cmd"
  set +e
  bash -c "$cmd" 2>&1
  local code=${PIPESTATUS[0]}
  set -e
  printf 'exit %s\n```\n' "$code"
}

{
  cat <<'EOF'
# What handclasp refuses instead of answering

Every case below once gave an answer, a panic or a wrong blame (issue "Nothing silently
wrong"); each is now a refusal with an exit code that says what kind of failure it is (2 bad
input, 3 a diverged simulation) and a message naming the cause. The rules are in the README's
exit-code table; the outputs here are real, written by `bash docs/refusals.sh`.
EOF
  block "Readings in degrees" "handclasp calibrate $R --readings out/refusals/degrees.csv"
  block "... read as degrees" "handclasp calibrate $R --readings out/refusals/degrees.csv --units deg | head -8"
  block "Four collinear clasps with 50 um of noise" "handclasp calibrate --points out/refusals/collinear.csv"
  block "A readings file cut short (a full disk)" "handclasp calibrate $R --readings out/refusals/cut.csv"
  block "A diverged validate experiment" "handclasp validate --set physics.finger_friction=5.0"
  block "A value the testbed would cap" "handclasp run --set controller.grip_force_n=1e9"
  block "Days of work asked for" "handclasp run --set clasps.count=100000000"
  block "A full stdout" "handclasp calibrate --points tests/data/example_points.csv > /dev/full"
  cp scenes/default.toml "$W/edited.toml"
  sed -i 's#"\.\./robots/#"../../robots/#' "$W/edited.toml"
  handclasp stress "$W/edited.toml" --trials 2 --set clasps.count=4 --out "$W/campaign" > /dev/null 2>&1
  sed -i 's/grip_force_n = 8.0/grip_force_n = 7.0/' "$W/edited.toml"
  block "A campaign resumed after its scene was edited" \
    "handclasp stress $W/edited.toml --trials 2 --set clasps.count=4 --out $W/campaign"
} > docs/refusals.md
echo "wrote docs/refusals.md" >&2
