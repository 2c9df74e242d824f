#!/usr/bin/env bash
# Writes docs/cells.md: a cell of three robots in the testbed and from readings, calibrated
# jointly, with its loop check, clean and with a wrongly taught probe TCP. Every block is the
# real output of the command shown; the campaign table is docs/cells_table.py's over the
# campaign docs/cells_campaign.sh leaves in out/cells_campaign (run that first: ~25 minutes).
#
#   bash docs/cells.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins >&2
H="$CARGO_TARGET_DIR/release/handclasp"
O=out/cells
# from an empty folder: a campaign refuses a folder holding an older one, and its block would
# then show only the refusal
rm -rf "$O"
mkdir -p "$O"
sed 's/probe_tcp_error_mm = \[0.0, 0.0, 0.0\]/probe_tcp_error_mm = [0.0, 2.0, 0.0]/' scenes/three_robots.toml > scenes/.cells-faulty.toml
sed 's/^kinematic_errors = true/kinematic_errors = false/; s/^joint_stiffness_nm_per_rad = 200000.0/joint_stiffness_nm_per_rad = 0.0/' \
  scenes/.cells-faulty.toml > scenes/.cells-faulty-noise-only.toml
sed '/^\[calibration\]/,/^$/d' scenes/three_robots.toml > scenes/.cells-noprior.toml
trap 'rm -f scenes/.cells-faulty.toml scenes/.cells-faulty-noise-only.toml scenes/.cells-noprior.toml' EXIT
show() { # command...: the command line and its stdout (and exit code when not 0)
  echo '```'
  local line="\$" a
  for a in "$@"; do
    [ "$a" = "$H" ] && a=handclasp
    case $a in *[\ \"\[\]]*) a="'$a'" ;; esac
    line="$line $a"
  done
  echo "$line"
  set +e
  "$@"
  local rc=$?
  set -e
  [ $rc = 0 ] || echo "(exit $rc)"
  echo '```'
}
{
cat <<'MD'
# Cells of three and more robots

*Written by `bash docs/cells.sh`: every block below is that script's real output.*

A cell file names any number of robots, `[robots.<name>]`, and the clasp graph, one
`[[clasps.pairs]]` per pair that clasps: the gripper robot, the probe robot, a count and a box
in the probe robot's base (and, optionally, the pair's own `plan` and `plan_candidates`). A
robot's tool may carry a probe, a gripper or both (a dual tool, `robots/dual_tool.urdf`, which
names its two TCPs with `probe_tip` and `gripper_tip`), so that three robots can form a loop.
The reference robot is `[cell] reference`, else the first table. `probe_tcp_error_mm` makes a
robot's true probe TCP differ from its nominal one (a wrongly taught TCP): the simulated tool
is the true one, the calibration sees the nominal one.

`scenes/three_robots.toml` is a triangle: a UR5e with the probe (the reference), a KR 6 with
the dual tool (grips the UR5e, offers its probe to the third) and a second UR5e with the
gripper. Its other tables are the default cell's.

| command | what it does with a cell |
|---|---|
| `handclasp run CELL` | each pair clasps in the testbed (the pairs at once on every core, `--jobs`), then every base is calibrated at once and judged against the truth (`--seed`, `--set`, `--rrd`, `--spawn` as for a scene) |
| `handclasp plan CELL --out PLAN.csv` | every pair's clasps designed for its own base (the plan in the cell's readings format) |
| `handclasp stress CELL --trials N --out DIR` | a campaign of cell runs, with per-base, per-loop and per-pair columns |
| `handclasp calibrate --cell CELL --readings CSV` | every base from a real cell's readings (the truth keys ignored) |
| `handclasp cell-readings CELL --out CSV` | a cell's readings without physics (inverse kinematics on the true chains) |

**Not built for cells yet**: `validate` (it refuses a cell file, naming what reads it),
`run --bag`, `plan --after`, and a design of all pairs' clasps jointly over every base (each
pair is designed for its own base transform).

## How the testbed runs a cell

Each pair runs as a two-robot scene does (the same phase machine, seat check and retries): the
probe robot as A, the gripper robot as B, the pair's count, box and plan. Every other robot of
the cell stands in the same Rapier world at its home, as its collision shapes fixed there (a
robot held on its brakes, not simulated as a multibody): touching one fails the clasp, naming
it. The world is built anew for each pair, the robots back at home. The readings of all pairs
then go to the calibration below as a real cell's would, through the nominal models.

## The calibration

1. Each pair alone: its own calibration (`probe_from_gripper`, the refined method).
2. A spanning tree from the reference (a robot's pairs with most clasps first) composes the
   pairwise results into a start for every base.
3. One robust least-squares problem over all bases at once: every clasp of every pair is a
   point-pair edge between two bases, weighted by its pair's residual scale, Huber's loss; the
   covariance of all bases (each base's 6x6 block and the cross-covariances) is the
   M-estimator's sandwich, plus the kinematic prior's share (below).
4. Beside it, *direct* (a robot's own pair with the reference) and *chained* (the pairwise
   results along the shortest path from the reference that avoids the direct pair).
5. **Loops**: for each loop of a cycle basis, the pairwise results composed around it should be
   the identity; its misclosure's covariance comes from the pairwise covariances and the prior,
   and `chi2 = m^T C^-1 m` (6 dof) fails the loop below p = 0.01.
6. **Edges**: each pair's residuals after the joint fit against the other pairs' (an F test on
   its share of the fit's redundancy, p < 0.01), flagged only where its residual scale is also 3
   times theirs (pairs of robots with kinematic errors differ by up to about 2x).
7. **Suspect**: when a check fails, each pair is left out in turn; the one pair whose removal
   lets the rest agree (loops and edges) is named. Where several would, none is: a single loop
   cannot say which of its pairs is wrong unless that pair's residuals show it.

8. **Identification across the pairs** (`[calibration] identify = ["joint-offsets",
   "link-lengths"]`): every robot's joint zero offsets and link lengths with every base at once,
   from all pairs' clasps (a robot in two pairs has one set of parameters, seen by both). The
   parameters the clasps cannot tell from the bases (every robot's first joint, for one) are
   held and listed; a Huber Gauss-Newton, re-linearised through the corrected chains until the
   parameters stand still. Its bases are the `identified` solution; each pair's coordination
   error through it is `joint-identified`.

The kinematic prior (`[calibration] joint_offset_sigma_deg`, `link_length_sigma_mm`, or
`calibrate --offset-sigma-deg --link-sigma-mm`) swings every robot's zero offsets and link
lengths by one sigma through every pairwise and the joint solution (a robot in two pairs moves
both alike, so the loop sees the correlation). Without it, the robots' kinematic errors fail
the loop check although every pair is right (below).

## A cell in the testbed

MD
show "$H" run scenes/three_robots.toml --out $O/run
cat <<'MD'

`result.json` holds `errors_by_solution` (`joint`, `direct`, `chained`: per robot but the
reference, `translation_mm` and `rotation_deg`), `bases`, `loops`, `edges`, `suspect_edge`,
`suspect_candidates`, `consistent`, and per pair its clasps, failed clasps, its own calibration's
error and `coordination_error_mm` (per model); `readings.csv` is the cell readings format below,
`truth.csv` each pair's truth per clasp with a `pair` column.

With `--rrd` the run is recorded: every robot under `world/<name>` in its own colour, the pairs
one after another on `sim_time` (the robots that stand by drawn still at their homes), and at
the end the clasp graph (a pair's edge red when its check flags it), each loop labelled with
its misclosure, chi-square and verdict, and the joint solution's bases:

MD
echo '```'
echo "\$ handclasp run scenes/three_robots.toml --rrd $O/three_robots.rrd --out $O/recorded | tail -3"
"$H" run scenes/three_robots.toml --rrd $O/three_robots.rrd --out $O/recorded 2>/dev/null | tail -3
echo '```'
cat <<'MD'

![the three-robot cell's recording in the Rerun viewer](three_robots_recording.png)

(The screenshot as docs/recordings.md takes one, headless, 14 s after the viewer opened.)

## Identification across the pairs

The same cell with `[calibration] identify` set (here by `--set`): each pair's own
identification (`identified`, per pair) and the identification across the pairs
(`joint-identified`), with every robot's parameters:

MD
show "$H" run scenes/three_robots.toml --set 'calibration.identify=["joint-offsets", "link-lengths"]' --out $O/identify
cat <<'MD'

## Plans and campaigns

`plan` designs each pair's clasps for that pair's own base transform (its criterion, box and
candidates; the other robots standing at their homes as obstacles), and writes them in the
cell's readings format, the targets to teach:

MD
show "$H" plan scenes/three_robots.toml --out $O/plan.csv
cat <<'MD'

`stress` runs campaigns of whole cell runs (`--trials`, `--sweep`, `--set`, `--jobs`,
`--shard`, resumable like any campaign); `summary.md` has a table per base and solution, per
loop and per pair, `summary.csv` a row per robot and solution, `error_cdf.png` every robot's
error distribution per solution:

MD
show "$H" stress scenes/three_robots.toml --trials 4 --jobs 2 --out $O/stress
cat <<'MD'

## A wrongly taught probe TCP

The KR 6's probe TCP taught 2 mm off (`probe_tcp_error_mm = [0.0, 2.0, 0.0]`): each pair's own
fit moves that pair's base to absorb most of it, but the loop does not close. With every error
of the cell on, the pairs' residuals do not tell which pair it is:

MD
show "$H" run scenes/.cells-faulty.toml --out $O/faulty
cat <<'MD'

With misalignment and sensor noise only (kinematic errors off, `sensors.joint_stiffness_nm_per_rad = 0`:
no gearbox wind-up), the faulty pair's residuals stand out and it is named:

MD
show "$H" run scenes/.cells-faulty-noise-only.toml --out $O/faulty-noise-only
cat <<'MD'

## Calibrating a real cell

The readings CSV: `clasp`, `pair` (`<gripper>/<probe>`), then every robot's joints as
`<robot>.<joint>` (rad; `--units deg`); a row fills its pair's two robots, the other columns
stay empty. The testbed's run above wrote one; `cell-readings` makes one without physics:

MD
show "$H" cell-readings scenes/three_robots.toml --seed 3 --out $O/readings.csv
echo
echo '```'
head -3 $O/readings.csv | cut -c1-150 | sed 's/$/ .../'
echo '```'
echo
show "$H" calibrate --cell scenes/three_robots.toml --readings $O/readings.csv --json $O/cell.json
cat <<'MD'

The JSON (`--json`) holds `bases` (each `reference_from_base` in every controller form, its
1-sigma and 6x6 covariance), `direct`, `chained`, `joint_covariance` (with
`covariance_robots`), `loops`, `edges`, `suspect_edge`, `suspect_candidates`, every pair's own
calibration under `pairwise`, and `consistent`. Exit 1 when a loop or an edge check fails (the
bases are still written), 2 for bad input.

`--identify joint-offsets,link-lengths` (or the file's `[calibration] identify`) identifies
every robot's kinematics across the pairs from the same readings; the JSON then also holds
`identification` (per robot its estimated and held parameters, per pair its residual check)
and `identified_bases`:

MD
echo '```'
echo "\$ handclasp calibrate --cell scenes/three_robots.toml --readings $O/readings.csv --identify joint-offsets,link-lengths | sed -n '/identification across/,\$p'"
"$H" calibrate --cell scenes/three_robots.toml --readings $O/readings.csv --identify joint-offsets,link-lengths | sed -n '/identification across/,$p'
echo '```'
cat <<'MD'

Without the prior (the same file with its `[calibration]` table removed), the same readings
fail the loop although no TCP is wrong; without a prior they do in 25 of 30 seeds:

MD
show "$H" calibrate --cell scenes/.cells-noprior.toml --readings $O/readings.csv
cat <<'MD'

## Figures

**In the testbed**, `bash docs/cells_campaign.sh` (`handclasp stress`, 30 trials a variant,
seven variants; the joint, direct and chained errors are the same trials' readings; a trial's
seed is in its `trials.jsonl` and `handclasp run --seed` replays it):

MD
if [ -d out/cells_campaign ]; then python3 docs/cells_table.py out/cells_campaign; else echo "(run bash docs/cells_campaign.sh first)"; fi
cat <<'MD'

- With misalignment and sensor noise only (v6) the joint solution's rms error is 0.70 of the
  direct pairs' and 0.40 of the chained ones' (the cells issue asks at most 0.9 and 0.65). With
  kinematic errors off but the gearboxes' wind-up under gravity left on (v1: what
  `sensors.kinematic_errors = false` alone does), each pair carries its own systematic error
  the noise covariances do not know, and the joint solution is *worse* than the direct pair
  (1.14): combining biased pairs by their noise does not average the biases. With every error
  on (v3) the joint solution is about as good as the direct pair (0.95).
- The loop check fails for a 2 mm TCP error in every trial of every variant (v2, v4, v7, v8)
  and never without one (v1, v3, v5, v6: no check fails in any of those 120 trials). The
  faulty pair is named in every trial where the robots' kinematic errors are off (v2, v7);
  with them on (v4) its residuals rarely stand out of the others' and it is named in 4 of 30
  (a triangle has one loop: the loop alone cannot say which pair). A faulty pair pulls the
  joint solution with it (v7: 2.6 times the direct pairs' error): leave the suspect pair out
  of the readings and calibrate again.
- Identifying every robot's joint offsets and link lengths across the pairs (v5) brings every
  pair's coordination error to at most 0.053 mm (`joint-identified`; the issue asks at most
  0.15 mm; the joint bases alone, 0.25 mm). The identification does not name a faulty pair
  either (v8: 9 of 30): the KR 6's probe sits off its flange axis, and most of a 2 mm error of
  that TCP is absorbed by the KR 6's wrist offsets and lengths (a residual scale of about
  0.009 mm remains, as in a clean cell) while its base moves by millimetres; the loop check on
  the pairwise base-only results still fails in every trial.

**Without physics** (`tests/cells.rs`, `tests/calib_cell.rs`; `cargo test --release cell --
--nocapture` prints them):

| | joint / direct rms | joint / chained rms | loop false alarms | 2 mm TCP error: loop fails | ... names the pair |
|---|---|---|---|---|---|
| `three_robots.toml`, `cell-readings`, 30 seeds, kinematic errors off | 0.730 | 0.472 | 0 / 30 | 30 / 30 | 30 / 30 |
| the same, kinematic errors on, the file's prior | | | 0 / 30 | 30 / 30 | 28 / 30 |
| the same, kinematic errors on, no prior | | | 25 / 30 | | |
| point-level triangle, 300 trials (`calib_cell`) | 0.692 | 0.357 | 2.0 % (any check 4.7 %) | 60 / 60 | 58 / 60 |

The joint solution's covariance predicts its error (rms over predicted 1.02, 300 trials); a
noise-free four-robot cell with two loops is recovered to 1e-9 with zero misclosures. Were each
pair's error the same 6-vector in one frame, the ratios would be sqrt(2/3) = 0.82 and
sqrt(1/3) = 0.58; at the base origins, metres from the clasps, the rotation errors' lever arms
add to the translation, more along a chain.

**Wall time** (docs/benchmarks.md): `handclasp run` runs a cell's pairs at once on every core
(`--jobs`; each pair's world and seed are its own, so the readings and results are the same as
in turn: a test compares them; a recording hears the pairs in turn). In one criterion run
(`cargo bench --bench scene -- "scene/default|cell/three_robots"`) the cell took 3.39 s at
once and 4.06 s in turn against the default scene's 0.94 s: 3.6 and 4.3 times (the cells issue
asks 3.5); five alternating `handclasp run`s gave 2.4 to 3.6 times at once (median 3.1). On
this machine's two cores each pair runs about 35 % slower while the other core works (1.2 s
alone, 1.75 s beside another), so two cores give 1.3 times, not 2. In turn, each pair costs
about 1.1 default scenes and the dual tool's designed pair about 1.8 (its 800 candidates; with
500 or 600 the design finds too few clasps 0.08 m apart at 5-6 of 30 seeds). The two others
draw random clasps.

## Refusals

A pair naming a robot the cell does not have, a robot clasping with itself, a pair of fewer than
4 clasps, a disconnected clasp graph, a dual tool without `probe_tip` / `gripper_tip`, and a
testbed key a pair's scene refuses are named at the cell file's line (exit 2); a readings row
naming a pair the cell does not have, a missing joint column or a bad number at the CSV's line
(exit 2).
MD
} > docs/cells.md
echo "wrote docs/cells.md" >&2
