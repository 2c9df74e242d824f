//! Whole scenes end to end: `cargo bench --bench scene`.
//!
//! `scene/default` is the whole `run` job (cell build, planning, 12 simulated clasps, four
//! calibrations); its throughput is the simulation's steps per second. Target: under 2 s.
//! `scene/real_arms` is the same job on `scenes/real_arms.toml` (a UR5 and a 7-joint xArm 7
//! with STL collision meshes, simulated as convex hulls), for the cost of real descriptions
//! against the default cell's primitives; `meshes/real_arms` is the part of it that loads
//! both robots' meshes and builds their hulls (once per run, for the testbed; the planner
//! loads them again). `cell/three_robots` is `run scenes/three_robots.toml`: three pairs of 12
//! clasps each (designed plans), every other robot standing in the world, and the joint
//! calibration of the cell; the cells issue asks it within 3.5 times `scene/default`.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handclasp::calib::Method;
use handclasp::geometry::collision_shapes;
use handclasp::run::{run_cell_file, run_scene};
use handclasp::scene::load_scene;
use handclasp::sim::NoObserver;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("scene");
    g.sample_size(10);
    for name in ["default", "real_arms"] {
        let scene = load_scene(Path::new(&format!("scenes/{name}.toml")), &[]).expect("scene");
        let steps = run_scene(&scene, Method::Refined, &mut NoObserver).expect("run").sim.steps;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(name, |b| b.iter(|| run_scene(&scene, Method::Refined, &mut NoObserver).expect("run")));
    }
    g.finish();
    let mut g = c.benchmark_group("cell");
    g.sample_size(10);
    // the pairs in turn, and at once on every core (`handclasp run`'s default)
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (name, jobs) in [("three_robots", 1), ("three_robots_parallel", cores)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                run_cell_file(Path::new("scenes/three_robots.toml"), None, &mut NoObserver, jobs).expect("cell run")
            })
        });
    }
    g.finish();
    let scene = load_scene(Path::new("scenes/real_arms.toml"), &[]).expect("scene");
    let (a, b) = (scene.a.model().unwrap(), scene.b.model().unwrap());
    let mut g = c.benchmark_group("meshes");
    g.bench_function("real_arms", |bench| {
        bench.iter(|| {
            let sa = collision_shapes(&a, &scene.packages, scene.a.collision).unwrap();
            let sb = collision_shapes(&b, &scene.packages, scene.b.collision).unwrap();
            sa.len() + sb.len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
