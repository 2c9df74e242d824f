#!/usr/bin/env bash
# Reruns what the README and docs/*.md show, into out/readme/ (one file per command, its stdout and stderr)
# and the campaigns' directories under out/, and redraws docs/*.png but the recording's
# screenshot (recordings.md says how to take that). For a change that moves
# the physics (a scene's [physics] or [controller] defaults): run this, then bring the README's and
# docs' blocks and figures in line with out/readme/. It edits neither.
#
#   bash docs/regenerate.sh            # everything (16 campaigns of about 30-45 s each on 2 cores)
#   bash docs/regenerate.sh quick      # the single runs only, no campaigns (about 1 minute)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins --examples
H="$CARGO_TARGET_DIR/release/handclasp"
X="$CARGO_TARGET_DIR/release/examples"
R=out/readme
mkdir -p "$R"
say() { echo "== $*" >&2; }
keep() { # name, command...: runs it, keeps stdout and stderr, and the exit code
  local name=$1
  shift
  say "$name"
  set +e
  "$@" > "$R/$name.txt" 2> "$R/$name.err"
  echo "exit $?" >> "$R/$name.err"
  set -e
}

keep run "$H" run scenes/default.toml
keep calibrate "$H" calibrate --scene scenes/default.toml --readings out/default/readings.csv
keep float_trace "$X/float_trace" scenes/default.toml clasps.count=4
keep validate "$H" validate --json out/validate.json
for s in physics.finger_friction=0.2 physics.finger_friction=1.0 controller.grip_force_n=4.0 controller.grip_force_n=16.0; do
  keep "validate_$s" "$H" validate --set "$s"
done
keep two_finger "$X/two_finger" 2 1
keep cross_slip "$X/cross_slip"
keep cross_slip_rapier "$X/cross_slip" 'physics.friction_projection="rapier"'
keep clasp_load "$X/clasp_load" scenes/default.toml 0 0 1 24 12 0
keep identify_run "$H" run scenes/identify.toml --out out/identify
keep plan "$H" plan scenes/default.toml --out out/plan.csv --json out/plan.json
keep plan_until "$H" plan scenes/default.toml --until 1.0,0.1 --out out/plan_until.csv
keep plan_next "$H" plan scenes/default.toml --after out/default/readings.csv --count 4 --out out/plan_next.csv
keep seeds_1_3 bash -c "for s in 1 2 3; do $H run scenes/default.toml --seed \$s --out out/seed\$s | grep -E 'clasps,|refined  translation'; done"
[ "${1:-}" = quick ] && exit 0

# the campaigns: the 100 seeds, the planning campaigns, the slip campaigns. A campaign
# resumes from the trials already in its directory, so each starts from an empty one (else
# trials from another binary or another default would be mixed in)
rm -rf out/seeds out/plan_campaign out/slip_stress out/slip_capacity
keep seeds "$H" stress scenes/default.toml --trials 100 --out out/seeds
NOISE=(--set sensors.kinematic_errors=false --set sensors.joint_stiffness_nm_per_rad=0 --set calibration.joint_offset_sigma_deg=0
  --set calibration.link_length_sigma_mm=0 --set calibration.joint_compliance_sigma_urad_per_nm=0)
for p in random d-optimal a-optimal; do
  keep "plan_$p" "$H" stress scenes/default.toml --trials 50 --set "clasps.plan=\"$p\"" --out "out/plan_campaign/$p"
  keep "plan_noise_$p" "$H" stress scenes/default.toml --trials 50 --set "clasps.plan=\"$p\"" "${NOISE[@]}" --out "out/plan_campaign/noise-$p"
  keep "plan_4_$p" "$H" stress scenes/default.toml --trials 50 --set "clasps.plan=\"$p\"" --set clasps.count=4 --out "out/plan_campaign/4-$p"
done
for p in random d-optimal; do
  keep "plan_identify_$p" "$H" stress scenes/identify.toml --trials 24 --set "clasps.plan=\"$p\"" --out "out/plan_campaign/identify-$p"
done
C=out/plan_campaign
keep compare "$H" stress compare $C/random $C/d-optimal $C/a-optimal --out docs/plan_campaign.png
keep compare_noise "$H" stress compare $C/noise-random $C/noise-d-optimal $C/noise-a-optimal --out docs/plan_campaign_noise.png
keep compare_4 "$H" stress compare $C/4-random $C/4-d-optimal $C/4-a-optimal --out docs/plan_campaign_4.png
keep compare_identify "$H" stress compare $C/identify-random $C/identify-d-optimal --out docs/plan_campaign_identify.png
keep slip_stress "$H" stress scenes/slip_stress.toml --out out/slip_stress
keep slip_plus_z "$H" stress scenes/slip_stress.toml --out out/slip_capacity/plus_z
keep slip_plus_x "$H" stress scenes/slip_stress.toml --set 'disturbance.direction_gripper=[1.0,0.0,0.0]' --out out/slip_capacity/plus_x
keep slip_no_load "$H" stress scenes/slip_stress.toml --sweep physics.finger_friction=0.05:1.0:5 --set disturbance.capacity_fraction=0.0 \
  --set motion.reject_unseated=true --trials 6 --out out/slip_capacity/no_load
cp out/seeds/error_cdf.png docs/default_seeds_cdf.png
cp out/slip_capacity/plus_x/error_vs_disturbance_capacity_fraction.png docs/slip_capacity_plus_x.png
cp out/slip_capacity/plus_z/error_vs_disturbance_capacity_fraction.png docs/slip_capacity_plus_z.png
cp out/slip_capacity/no_load/error_vs_physics_finger_friction.png docs/slip_centring_friction.png
say "done: out/readme/, out/seeds, out/plan_campaign, out/slip_*, docs/*.png"
