//! The default scene end to end: `cargo bench --bench scene`.
//!
//! `scene/default` is the whole `run` job (cell build, planning, 12 simulated clasps, four
//! calibrations); its throughput is the simulation's steps per second. Target: under 2 s.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handclasp::calib::Method;
use handclasp::run::run_scene;
use handclasp::scene::load_scene;
use handclasp::sim::NoObserver;

fn bench(c: &mut Criterion) {
    let scene = load_scene(Path::new("scenes/default.toml"), &[]).expect("default scene");
    let steps = run_scene(&scene, Method::Refined, &mut NoObserver).expect("run").sim.steps;
    let mut g = c.benchmark_group("scene");
    g.sample_size(10);
    g.throughput(Throughput::Elements(steps));
    g.bench_function("default", |b| b.iter(|| run_scene(&scene, Method::Refined, &mut NoObserver).expect("run")));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
