//! Clasp planning timings: `cargo bench --bench plan`.
//!
//! `plan/default/<criterion>/2000` is `handclasp plan scenes/default.toml` end to end without
//! the output: 2000 candidates drawn in the default cell's box, each planned (IK for A and for
//! B's far stand-off, stand-off and 30 approach waypoints) and checked for clearance along B's
//! moves with parry3d against both robots' URDF collision geometry, on every core; then 12
//! selected (greedy, exchange with restarts), ordered, and A's moves between them checked.
//! The target is under 10 s for 2000 candidates with the collision checks.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use handclasp::kinematics::{ChainSpec, RobotModel};
use handclasp::plan::design::Criterion as Design;
use handclasp::plan::{DesignSettings, design_clasps};

fn bench(c: &mut Criterion) {
    let scene = handclasp::scene::load_scene(Path::new("scenes/default.toml"), &[]).expect("default scene");
    let load =
        |r: &handclasp::scene::RobotSpec| RobotModel::load(&r.arm, Some(&r.tool), &ChainSpec::default()).unwrap();
    let (a, b) = (load(&scene.a), load(&scene.b));
    let mut group = c.benchmark_group("plan");
    group.sample_size(10);
    for criterion in [Design::D, Design::A] {
        let settings = DesignSettings::from_settings(&scene.plan_settings(), criterion, 12);
        let plan_settings = scene.plan_settings();
        group.bench_function(format!("default/{criterion}/2000"), |bench| {
            bench.iter(|| design_clasps(&a, &b, &plan_settings, &settings, &[], &mut |_, _| {}).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
