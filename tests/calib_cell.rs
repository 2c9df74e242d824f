//! Cells of three and four robots: the joint solution against the truth and against the
//! pairwise (direct, chained) results, and the loop and edge checks against their statistics.
//!
//! Point-level model (no kinematics): robots stand on a circle of radius 0.7 m, each base
//! turned to face the centre and tilted by up to 1 deg; the clasps of a pair lie in a 0.4 m
//! cube centred between the two bases, raised 0.3 m. Each measured point carries isotropic
//! Gaussian noise `SIGMA` per axis in both bases. A wrongly taught probe TCP (`e` in the tool
//! frame) moves the probe robot's measured point by `-R_tool e`, where the tool points from
//! the probe base toward the gripper base, tilted at random by up to 15 deg (the scenes'
//! `probe_tilt_deg`).

use handclasp::calib::{CellEdge, CellOptions, CellProblem, ClaspPair, calibrate_cell};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::common::*;

const SIGMA: f64 = 10e-6;

fn bases(rng: &mut ChaCha8Rng, n: usize) -> Vec<Isometry3<f64>> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let tilt = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), 0.0) * 1f64.to_radians();
            Isometry3::from_parts(
                Translation3::new(0.7 * a.cos(), 0.7 * a.sin(), rng.random_range(-0.05..0.05)),
                UnitQuaternion::from_scaled_axis(tilt)
                    * UnitQuaternion::from_euler_angles(0.0, 0.0, a + std::f64::consts::PI),
            )
        })
        .collect()
}

/// A random unit rotation within `max_deg` of the identity.
fn tilt(rng: &mut ChaCha8Rng, max_deg: f64) -> UnitQuaternion<f64> {
    let axis = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
    UnitQuaternion::from_scaled_axis(axis.normalize() * rng.random_range(0.0..max_deg).to_radians())
}

/// `clasps` clasps of `gripper` on `probe`; `tcp_error` is the probe robot's TCP error (tool frame).
fn edge(
    rng: &mut ChaCha8Rng,
    world: &[Isometry3<f64>],
    gripper: usize,
    probe: usize,
    clasps: usize,
    sigma: f64,
    tcp_error: Option<Vector3<f64>>,
) -> CellEdge {
    let (g, p) = (world[gripper], world[probe]);
    let centre = (g.translation.vector + p.translation.vector) / 2.0 + Vector3::new(0.0, 0.0, 0.3);
    let towards = (g.translation.vector - p.translation.vector).normalize();
    let aim = UnitQuaternion::rotation_between(&Vector3::z(), &towards).unwrap_or_else(UnitQuaternion::identity);
    let pairs = (0..clasps)
        .map(|c| {
            let w = Point3::from(
                centre
                    + Vector3::new(
                        rng.random_range(-0.2..0.2),
                        rng.random_range(-0.2..0.2),
                        rng.random_range(-0.2..0.2),
                    ),
            );
            let mut in_probe = p.inverse_transform_point(&w);
            if let Some(e) = tcp_error {
                let tool_in_world = tilt(rng, 15.0) * aim;
                in_probe -= p.rotation.inverse() * (tool_in_world * e);
            }
            let in_gripper = g.inverse_transform_point(&w);
            ClaspPair::new(
                format!("{gripper}-{probe}-{c}"),
                in_probe + gauss3(rng) * sigma,
                in_gripper + gauss3(rng) * sigma,
            )
        })
        .collect();
    CellEdge { gripper, probe, pairs }
}

fn names(n: usize) -> Vec<String> {
    (0..n).map(|k| format!("r{k}")).collect()
}

fn error(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    let d = est.inverse() * truth;
    (d.translation.vector.norm(), d.rotation.angle())
}

#[test]
fn a_noise_free_four_robot_cell_with_two_loops_is_recovered_exactly() {
    let mut rng = rng(4);
    let world = bases(&mut rng, 4);
    // 0-1-2-3-0 and the diagonal 0-2: two independent loops.
    let edges: Vec<CellEdge> = [(1, 0), (2, 1), (3, 2), (0, 3), (2, 0)]
        .iter()
        .map(|&(g, p)| edge(&mut rng, &world, g, p, 6, 0.0, None))
        .collect();
    let cell =
        calibrate_cell(&CellProblem { robots: names(4), reference: 0, edges, prior: None }, &CellOptions::default())
            .unwrap();
    assert_eq!(cell.loops.len(), 2, "5 edges over 4 robots: 2 independent loops");
    for r in 1..4 {
        let truth = world[0].inverse() * world[r];
        let (t, a) = error(&cell.bases[r].reference_from_base, &truth);
        assert!(t < 1e-9 && a < 1e-9, "robot {r}: {t:e} m, {a:e} rad");
        for (what, x) in [("direct", cell.direct[r]), ("chained", cell.chained[r])] {
            if let Some(x) = x {
                let (t, a) = error(&x, &truth);
                assert!(t < 1e-9 && a < 1e-9, "robot {r} {what}: {t:e} m, {a:e} rad");
            }
        }
    }
    assert!(cell.chained[2].is_some() && cell.direct[1].is_some() && cell.direct[2].is_some());
    for l in &cell.loops {
        assert!(l.misclosure_mm < 1e-9 && l.misclosure_deg < 1e-9, "{} mm {} deg", l.misclosure_mm, l.misclosure_deg);
        assert_eq!(l.robots.len(), l.edges.len());
    }
    assert_eq!(cell.joint_covariance.nrows(), 18);
}

/// A triangle in which every pair clasps: robot 1 carries a dual tool (grips 0, is gripped by 2).
fn triangle(rng: &mut ChaCha8Rng, world: &[Isometry3<f64>], clasps: usize, fault: Option<Vector3<f64>>) -> CellProblem {
    let edges = vec![
        edge(rng, world, 1, 0, clasps, SIGMA, None),
        edge(rng, world, 2, 1, clasps, SIGMA, fault),
        edge(rng, world, 2, 0, clasps, SIGMA, None),
    ];
    CellProblem { robots: names(3), reference: 0, edges, prior: None }
}

#[test]
fn the_joint_solution_beats_direct_and_chained_pairs_and_the_checks_hold_their_false_alarm_rate() {
    // 300 triangles of 12 clasps per pair. Were each pair's error the same 6-vector in one
    // frame, the joint error's rms would be sqrt(2/3) = 0.82 of the direct pair's and
    // sqrt(1/3) = 0.58 of the chain's; at the base origins, 0.5-0.7 m from the clasps, the
    // rotation errors' lever arms count too, and a chain adds them up. The issue asks at most
    // 0.9 and 0.65. The rms over 300 trials x 2 robots x 3 axes is known to about 2%, and
    // the joint covariance must predict it (within 10%: its own sampling error and the
    // first-order approximation).
    const TRIALS: usize = 300;
    let mut rng = rng(25);
    let (mut joint, mut direct, mut chained, mut predicted) = (0.0, 0.0, 0.0, 0.0);
    let (mut loop_alarms, mut any_alarms) = (0, 0);
    let mut world = bases(&mut rng, 3);
    for trial in 0..TRIALS {
        if trial % 10 == 0 {
            world = bases(&mut rng, 3);
        }
        let cell = calibrate_cell(&triangle(&mut rng, &world, 12, None), &CellOptions::default()).unwrap();
        for r in 1..3 {
            let truth = world[0].inverse() * world[r];
            joint += error(&cell.bases[r].reference_from_base, &truth).0.powi(2);
            predicted += (3..6).map(|k| cell.bases[r].covariance[(k, k)]).sum::<f64>();
            direct += error(&cell.direct[r].unwrap(), &truth).0.powi(2);
            chained += error(&cell.chained[r].unwrap(), &truth).0.powi(2);
        }
        loop_alarms += cell.loops.iter().any(|l| !l.consistent) as usize;
        any_alarms += (!cell.consistent()) as usize;
    }
    let (rd, rc) = ((joint / direct).sqrt(), (joint / chained).sqrt());
    let honesty = (joint / predicted).sqrt();
    eprintln!(
        "joint / direct {rd:.3}, joint / chained {rc:.3}, joint rms / predicted {honesty:.3}; false alarms: loop \
         {:.1}%, any check {:.1}%",
        100.0 * loop_alarms as f64 / TRIALS as f64,
        100.0 * any_alarms as f64 / TRIALS as f64
    );
    assert!(rd <= 0.9, "joint / direct = {rd}");
    assert!(rc <= 0.65, "joint / chained = {rc}");
    assert!((honesty - 1.0).abs() < 0.1, "joint rms over its predicted 1-sigma: {honesty}");
    // At loop_alpha = edge_alpha = 0.01: 1% for the loop, about 4% for any of loop and 3 edges.
    // The binomial standard error at 300 trials is 0.6% and 1.1%: the bounds are 3 and 2 of them.
    assert!(loop_alarms as f64 / TRIALS as f64 <= 0.03, "loop false alarms {loop_alarms} of {TRIALS}");
    assert!(any_alarms as f64 / TRIALS as f64 <= 0.065, "false alarms {any_alarms} of {TRIALS}");
}

#[test]
fn a_wrongly_taught_probe_tcp_fails_the_loop_and_names_its_edge() {
    // 2 mm of TCP error on robot 1's probe (the dual-tool robot, probe only in the pair 2-1).
    const TRIALS: usize = 60;
    let mut rng = rng(2);
    let (mut failed, mut named) = (0, 0);
    for _ in 0..TRIALS {
        let world = bases(&mut rng, 3);
        let dir = gauss3(&mut rng).normalize();
        let cell = calibrate_cell(&triangle(&mut rng, &world, 12, Some(dir * 2e-3)), &CellOptions::default()).unwrap();
        failed += cell.loops.iter().any(|l| !l.consistent) as usize;
        named += (cell.suspect_edge == Some(1)) as usize;
    }
    eprintln!("2 mm probe TCP error: loop fails {failed} of {TRIALS}, faulty edge named {named}");
    assert!(failed as f64 >= 0.95 * TRIALS as f64, "loop failed {failed} of {TRIALS}");
    assert!(named as f64 >= 0.9 * TRIALS as f64, "named {named} of {TRIALS}");
}

#[test]
fn a_disconnected_graph_and_a_pair_with_too_few_clasps_are_refused_naming_them() {
    let mut rng = rng(9);
    let world = bases(&mut rng, 4);
    let edges = vec![edge(&mut rng, &world, 1, 0, 6, SIGMA, None), edge(&mut rng, &world, 3, 2, 6, SIGMA, None)];
    let err =
        calibrate_cell(&CellProblem { robots: names(4), reference: 0, edges, prior: None }, &CellOptions::default())
            .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("not connected") && msg.contains("`r2`") && msg.contains("`r3`"), "{msg}");
    let edges = vec![edge(&mut rng, &world, 1, 0, 6, SIGMA, None), edge(&mut rng, &world, 2, 1, 2, SIGMA, None)];
    let msg =
        calibrate_cell(&CellProblem { robots: names(3), reference: 0, edges, prior: None }, &CellOptions::default())
            .unwrap_err()
            .to_string();
    assert!(msg.contains("gripper `r2` / probe `r1`") && msg.contains("at least"), "{msg}");
}
