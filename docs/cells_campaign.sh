#!/usr/bin/env bash
# The cells issue's figures in the testbed: scenes/three_robots.toml at seeds 1..N (default 30)
# in seven variants, each seed a whole `handclasp run` (three pairs of 12 clasps), then the
# table docs/cells.md shows. About 5 s a run: 7 x 30 runs take about 20 minutes on 2 cores.
#
#   bash docs/cells_campaign.sh [N]
#
# v1 kinematic errors off            v2 v1 + a 2 mm probe TCP error on kr6
# v3 every error (the scene as shipped, its [calibration] prior)
# v4 v3 + the TCP error              v5 v3 + identify joint-offsets, link-lengths per pair
# v6 misalignment and sensor noise only (kinematic errors off, joint_stiffness = 0: no wind-up)
# v7 v6 + the TCP error
# The TCP error is 2 mm along the probe TCP's x, y, z axis in turn (seed mod 3).
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-30}
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins >&2
O=out/cells_campaign
mkdir -p "$O"
# a copy: a rebuild during the campaign does not change the binary half way
cp "$CARGO_TARGET_DIR/release/handclasp" "$O/handclasp"
H="$O/handclasp"
for v in v1 v2 v3 v4 v5 v6 v7; do
  for s in $(seq 1 "$N"); do
    t=scenes/.campaign-$v-$s.toml
    sed "s/^seed = 2025/seed = $s/" scenes/three_robots.toml > "$t"
    case $v in
      v1|v2) sed -i 's/^kinematic_errors = true/kinematic_errors = false/' "$t" ;;
      v6|v7) sed -i 's/^kinematic_errors = true/kinematic_errors = false/; s/^joint_stiffness = 200000.0/joint_stiffness = 0.0/' "$t" ;;
      v5) sed -i 's/^\[calibration\]/[calibration]\nidentify = ["joint-offsets", "link-lengths"]/' "$t" ;;
    esac
    case $v in
      v2|v4|v7)
        e=("[2.0, 0.0, 0.0]" "[0.0, 2.0, 0.0]" "[0.0, 0.0, 2.0]")
        sed -i "s/probe_tcp_error_mm = \[0.0, 0.0, 0.0\]/probe_tcp_error_mm = ${e[$((s % 3))]}/" "$t" ;;
    esac
    set +e
    "$H" run "$t" --out "$O/$v-$s" > "$O/$v-$s.txt" 2> "$O/$v-$s.err"
    echo "$v seed $s: exit $?" >&2
    set -e
    rm -f "$t"
  done
done
python3 docs/cells_table.py "$O" "$N"
