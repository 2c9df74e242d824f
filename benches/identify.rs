//! Kinematic identification timings: `cargo bench --bench identify`.
//!
//! `identify/30/<set>` identifies the base transform with both robots' joint offsets (and
//! link lengths) from 30 synthetic clasps of the default cell (UR5e with the probe, KR 6 R900
//! with the gripper), 0.02 mm point noise: the target is under 20 ms for offsets and
//! lengths. Everything an identification returns is included (identifiability at generic
//! clasps, robust rounds, covariance with the prior's model-error term, reasons).

use std::path::Path;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use handclasp::calib::{IdentifyOptions, JointClasp, KinematicPrior, identify};
use handclasp::kinematics::{ChainSpec, JointCorrections, RobotModel, SyntheticRobot, clasp_readings};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let scene = handclasp::scene::load_scene(Path::new("scenes/default.toml"), &[]).expect("default scene");
    let load =
        |r: &handclasp::scene::RobotSpec| RobotModel::load(&r.arm, Some(&r.tool), &ChainSpec::default()).unwrap();
    let (a, b) = (load(&scene.a), load(&scene.b));
    let truth = scene.truth_base_a_from_base_b();
    let errors = |offsets_deg: &[f64], lengths_mm: &[f64]| JointCorrections {
        zero_offsets: offsets_deg.iter().map(|d| d.to_radians()).collect(),
        link_lengths_m: lengths_mm.iter().map(|m| m * 1e-3).collect(),
        compliance_rad_per_nm: vec![0.0; 6],
    };
    let ta = errors(
        &scene.a.zero_offsets_rad.iter().map(|r| r.to_degrees()).collect::<Vec<_>>(),
        &[0.0, 0.0, 0.2, 0.05, -0.05, 0.05],
    );
    let tb = errors(
        &scene.b.zero_offsets_rad.iter().map(|r| r.to_degrees()).collect::<Vec<_>>(),
        &[-0.1, 0.15, -0.1, 0.05, 0.1, -0.05],
    );
    let mut rng = ChaCha8Rng::seed_from_u64(30);
    let mut clasps = Vec::new();
    while clasps.len() < 30 {
        let p = Point3::new(rng.random_range(0.45..0.75), rng.random_range(-0.2..0.2), rng.random_range(0.25..0.5));
        let (mut qa, mut qb) = (scene.a.home.clone(), scene.b.home.clone());
        for k in 3..6 {
            qa[k] += rng.random_range(-0.8..0.8);
            qb[k] += rng.random_range(-0.8..0.8);
        }
        let noisy = p + Vector3::from_fn(|_, _| 2e-5 * (rng.random::<f64>() - 0.5) * 3.46);
        let got = clasp_readings(
            SyntheticRobot { nominal: &a.chain, truth: &ta },
            SyntheticRobot { nominal: &b.chain, truth: &tb },
            &truth,
            &[noisy],
            &[(qa, qb)],
        );
        if let Some(Some((q_a, q_b))) = got.into_iter().next() {
            clasps.push(JointClasp { id: format!("c{}", clasps.len() + 1), q_a, q_b, torques: None });
        }
    }
    let prior = KinematicPrior {
        zero_offset_sigma_rad: 0.015f64.to_radians(),
        link_length_sigma_m: 0.12e-3,
        compliance_sigma_rad_per_nm: None,
    };
    let mut g = c.benchmark_group("identify/30");
    for set in ["none", "joint-offsets", "joint-offsets,link-lengths"] {
        let opts = IdentifyOptions { params: set.parse().unwrap(), prior: Some(prior), ..Default::default() };
        g.bench_with_input(BenchmarkId::from_parameter(set), &clasps, |bch, cl| {
            bch.iter(|| identify(cl, &a.chain, &b.chain, &opts).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
