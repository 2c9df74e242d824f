#!/usr/bin/env bash
# Writes docs/cells.md: a cell of three robots calibrated jointly, with its loop check, clean
# and with a wrongly taught probe TCP. Real outputs of the commands shown.
#
#   bash docs/cells.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/handclasp/target}" CARGO_INCREMENTAL=0
cargo build --release --locked --bins >&2
H="$CARGO_TARGET_DIR/release/handclasp"
O=out/cells
mkdir -p "$O"
sed 's/probe_tcp_error_mm = \[0.0, 0.0, 0.0\]/probe_tcp_error_mm = [0.0, 2.0, 0.0]/' scenes/three_robots.toml > scenes/.cells-faulty.toml
sed '/^\[calibration\]/,$d' scenes/three_robots.toml > scenes/.cells-noprior.toml
trap 'rm -f scenes/.cells-faulty.toml scenes/.cells-noprior.toml' EXIT
show() { # command...: the command line and its stdout (and exit code when not 0)
  echo '```'
  echo "\$ ${*/#$H/handclasp}"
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
`[[clasps.pairs]]` per pair that clasps: the gripper robot, the probe robot, and (for
synthetic clasps) a count and a box in the probe robot's base. A robot's tool may carry a probe,
a gripper or both (a dual tool, `robots/dual_tool.urdf`, which names its two TCPs with
`probe_tip` and `gripper_tip`), so that three robots can form a loop. The reference robot is
`[cell] reference`, else the first table. A scene file serves: `calibrate --cell` reads the
robot tables and the pairs and ignores the rest, and the truth keys too.

`scenes/three_robots.toml` is a triangle: a UR5e with the probe (the reference), a KR 6 with the
dual tool (grips the UR5e, offers its probe to the third) and a second UR5e with the gripper.

**What is and is not built.** The calibration of a cell, its checks, the readings format and
its refusals are real and tested (`tests/calib_cell.rs`, `tests/cells.rs`). The physics testbed
does not run cells yet (`handclasp run` refuses a cell file, saying so): the readings below
come from `handclasp cell-readings`, inverse kinematics on the true chains with a clasp's
misalignment (10 um per axis) and encoder noise (half a count), without contact mechanics.
`plan`, `stress` and recordings of cells, and identification of a robot's kinematics from all
its pairs, are not built either.

## The method

1. Each pair alone: its own calibration (`probe_from_gripper`, the refined method).
2. A spanning tree from the reference (a robot's pairs with most clasps first) composes the
   pairwise results into a start for every base.
3. One robust least-squares problem over all bases at once: every clasp of every pair is a
   point-pair edge between two bases, weighted by its pair's residual scale, Huber's loss;
   the covariance of all bases (each base's 6x6 block and the cross-covariances) is the
   M-estimator's sandwich.
4. Beside it, *direct* (a robot's own pair with the reference) and *chained* (the pairwise
   results along the shortest path from the reference that avoids the direct pair).
5. **Loops**: for each loop of a cycle basis, the pairwise results composed around it should
   be the identity; its misclosure's covariance comes from the pairwise covariances, and
   `chi2 = m^T C^-1 m` (6 dof) fails the loop below p = 0.01.
6. **Edges**: each pair's residuals after the joint fit against the other pairs' (an F test
   on its share of the fit's redundancy); flagged below p = 0.01.
7. **Suspect**: when a check fails, each pair is left out in turn; the one whose removal lets
   the rest agree (loops and edges) is named, with any others that would do as well.

## A clean cell

Readings with the robots' kinematic errors off (see below why):

MD
show "$H" cell-readings scenes/three_robots.toml --seed 3 --no-kinematic-errors --out $O/readings.csv
echo
show "$H" calibrate --cell scenes/three_robots.toml --readings $O/readings.csv --json $O/cell.json
cat <<'MD'

The readings CSV: `clasp`, `pair` (`<gripper>/<probe>`), then every robot's joints as
`<robot>.<joint>`; a row fills its pair's two robots, the other columns stay empty:

MD
echo '```'
head -3 $O/readings.csv | cut -c1-160 | sed 's/$/ .../'
echo '```'
cat <<'MD'

The JSON (`--json`) holds `bases` (each `reference_from_base` in every controller form, its
1-sigma and 6x6 covariance), `direct`, `chained`, `joint_covariance` (with
`covariance_robots`), `loops`, `edges`, `suspect_edge`, `suspect_candidates`, every pair's own
calibration under `pairwise`, and `consistent`.

## A wrongly taught probe TCP

The same cell with the KR 6's probe TCP taught 2 mm off (`probe_tcp_error_mm = [0.0, 2.0, 0.0]`
in a copy of the file, which only the readings use): no single pair can see it, since the
pair's own fit moves the base to absorb most of it, but the loop does not close, and leaving
out the pair in which the KR 6 offers its probe lets the rest agree.

MD
show "$H" cell-readings scenes/.cells-faulty.toml --seed 3 --no-kinematic-errors --out $O/faulty.csv
echo
show "$H" calibrate --cell scenes/three_robots.toml --readings $O/faulty.csv
cat <<'MD'

## Kinematic errors and the kinematic prior

With the robots' stated kinematic errors on (zero offsets 0.01-0.02 deg, link lengths
0.05-0.2 mm: the `cell-readings` default), each pair's result is biased by them beyond what
its noise alone says. The cell file's `[calibration]` prior (`joint_offset_sigma_deg`,
`link_length_sigma_mm`; or `--offset-sigma-deg` / `--link-sigma-mm`) puts their share into
the bases' and the loops' covariances: every robot's zero offsets and link lengths swung by
one sigma through every pairwise and the joint solution (a robot in two pairs moves both
alike, so the loop sees the correlation). `scenes/three_robots.toml` states 0.015 deg and
0.12 mm:

MD
show "$H" cell-readings scenes/three_robots.toml --seed 3 --out $O/kinematic.csv
echo
show "$H" calibrate --cell scenes/three_robots.toml --readings $O/kinematic.csv
cat <<'MD'

Without the prior (the same file with its `[calibration]` table removed) the same readings
fail the loop, as they do in 25 of 30 seeds: a failing loop then says "the pairs disagree by
more than their noise", of which a wrong TCP is only one cause.

MD
show "$H" calibrate --cell scenes/.cells-noprior.toml --readings $O/kinematic.csv
cat <<'MD'

## Figures

Measured from the same readings (`tests/cells.rs`, `tests/calib_cell.rs`; `cargo test --release
cells -- --nocapture` prints them):

| | joint / direct rms | joint / chained rms | loop false alarms | 2 mm TCP error: loop fails | ... names the pair |
|---|---|---|---|---|---|
| `three_robots.toml`, 30 seeds, kinematic errors off | 0.730 | 0.472 | 0 / 30 | 30 / 30 | 30 / 30 |
| the same, kinematic errors on, the file's prior | | | 0 / 30 | 30 / 30 | 28 / 30 |
| the same, kinematic errors on, no prior | | | 25 / 30 | | |
| point-level triangle, 300 trials (`calib_cell`) | 0.692 | 0.357 | 2.0 % (any check 4.7 %) | 60 / 60 | 58 / 60 |

The joint solution's covariance predicts its error: rms over predicted 1.02 (300 trials). A
noise-free four-robot cell with two loops is recovered to 1e-9 with zero misclosures.
Were each pair's error the same 6-vector in one frame, the ratios would be sqrt(2/3) = 0.82 and
sqrt(1/3) = 0.58; at the base origins, metres from the clasps, the rotation errors' lever arms
add to the translation, more along a chain, so the joint solution gains more.

## Refusals

A pair naming a robot the cell does not have, a robot cannot clasp with itself, a pair of
fewer than 4 clasps, a disconnected clasp graph, and a dual tool without `probe_tip` /
`gripper_tip` are refused at the cell file's line (exit 2); a readings row naming a pair the
cell does not have, a missing joint column or a bad number at the CSV's line (exit 2).
MD
} > docs/cells.md
echo "wrote docs/cells.md" >&2
