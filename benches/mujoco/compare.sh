#!/usr/bin/env bash
# The default cell in handclasp's Rapier testbed and in MuJoCo, side by side in one run:
#   bash benches/mujoco/compare.sh            (needs `pip install mujoco`; builds the example)
# The testbed runs the default scene (12 clasps) with its step timer (examples/step_timing);
# the MuJoCo cell (benches/mujoco/mujoco_cell.py) then makes the same clasps from the run's
# readings at the testbed's step (1/240 s) and at MuJoCo's default 2 ms. Prints both JSONs and
# the ratios: per step (all steps; steps in contact) and per clasp (handclasp's whole job
# against MuJoCo's physics alone, and against the whole Python cell).
set -euo pipefail
cd "$(dirname "$0")/../.."
python3 -c "import mujoco" 2>/dev/null || { echo "MuJoCo's Python package is missing: pip install mujoco" >&2; exit 2; }
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --release --locked --example step_timing >/dev/null 2>&1 || cargo build --release --locked --example step_timing
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$CARGO_TARGET_DIR/release/handclasp" run scenes/default.toml --out "$out/run" >/dev/null 2>"$out/run.err" || { cat "$out/run.err" >&2; exit 1; }
ours=$("$CARGO_TARGET_DIR/release/examples/step_timing" scenes/default.toml)
mj240=$(python3 benches/mujoco/mujoco_cell.py "$out/run/readings.csv" --dt 0.004166666666666667)
mj2ms=$(python3 benches/mujoco/mujoco_cell.py "$out/run/readings.csv" --dt 0.002)
echo "handclasp:        $ours"
echo "mujoco 1/240 s:   $mj240"
echo "mujoco 2 ms:      $mj2ms"
python3 - "$ours" "$mj240" "$mj2ms" <<'EOF'
import json, sys
o, m, m2 = (json.loads(a) for a in sys.argv[1:])
mj_clasp = lambda j: j["mj_step_us"] * j["steps"] / j["clasps"] / 1e3
print(f"per step (same 1/240 s step), all steps:  {o['step_us']:.1f} us vs {m['mj_step_us']:.1f} us: {o['step_us'] / m['mj_step_us']:.2f}x")
print(f"per step (same 1/240 s step), in contact: {o['step_in_contact_us']:.1f} us vs {m['mj_step_in_contact_us']:.1f} us: {o['step_in_contact_us'] / m['mj_step_in_contact_us']:.2f}x")
for name, j in (("1/240 s", m), ("2 ms", m2)):
    print(f"per clasp, MuJoCo at {name} ({j['held']}/{j['clasps']} held, {j['sim_time_s'] / j['clasps']:.2f} s simulated a clasp): "
          f"handclasp's whole job {1e3 * o['wall_per_clasp_s']:.1f} ms ({o['sim_time_s'] / o['clasps']:.2f} s simulated) vs "
          f"MuJoCo's mj_step alone {mj_clasp(j):.1f} ms: {1e3 * o['wall_per_clasp_s'] / mj_clasp(j):.2f}x; "
          f"vs the whole Python cell {1e3 * j['wall_per_clasp_s']:.1f} ms: {o['wall_per_clasp_s'] / j['wall_per_clasp_s']:.2f}x")
EOF
