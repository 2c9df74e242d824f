#!/usr/bin/env bash
# The cells issue's figures in the testbed: `handclasp stress scenes/three_robots.toml` in seven
# variants of 30 trials (each trial a whole cell run: three pairs of 12 clasps, its own seed),
# then the table docs/cells.md shows. About 5 s a trial on one core: 210 trials take about
# 10 minutes on 2 cores.
#
#   bash docs/cells_campaign.sh [N]      (N trials a variant, default 30)
#
# v1 kinematic errors off            v2 v1 + a 2 mm probe TCP error on kr6
# v3 every error (the scene as shipped, its [calibration] prior)
# v4 v3 + the TCP error              v5 v3 + identify joint-offsets, link-lengths
# v6 misalignment and sensor noise only (kinematic errors off, joint_stiffness_nm_per_rad = 0: no wind-up)
# v7 v6 + the TCP error              v8 v4 + identify joint-offsets, link-lengths
# The TCP error is 2 mm along the probe TCP's x, y and z axis, a third of the trials each.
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
C=scenes/three_robots.toml
off=(--set sensors.kinematic_errors=false)
quiet=(--set sensors.kinematic_errors=false --set sensors.joint_stiffness_nm_per_rad=0.0)
ident=(--set 'calibration.identify=["joint-offsets", "link-lengths"]')
campaign() { # name trials args...
  local name=$1 n=$2
  shift 2
  "$H" stress "$C" --trials "$n" --jobs 2 --out "$O/$name" "$@" > "$O/$name.txt" 2> "$O/$name.err"
  echo "$name: $(head -1 "$O/$name.txt")" >&2
}
faulty() { # name args...: the TCP error along x, y, z, a third of N each
  local name=$1
  shift
  local axis=0
  for e in "[2.0, 0.0, 0.0]" "[0.0, 2.0, 0.0]" "[0.0, 0.0, 2.0]"; do
    campaign "$name-$axis" $((N / 3)) "$@" --set "robots.kr6.probe_tcp_error_mm=$e"
    axis=$((axis + 1))
  done
}
campaign v1 "$N" "${off[@]}"
faulty v2 "${off[@]}"
campaign v3 "$N"
faulty v4
campaign v5 "$N" "${ident[@]}"
campaign v6 "$N" "${quiet[@]}"
faulty v7 "${quiet[@]}"
faulty v8 "${ident[@]}"
python3 docs/cells_table.py "$O"
