//! The testbed's physics step, in contact: `cargo bench --bench step`.
//!
//! One iteration is one step of the default cell while a clasp is closed (fingers closing,
//! squeezing, settling: the two arms and the probe in contact), timed from the end of the
//! previous step (so with the controllers' work between steps) by [`StepTimer`]; the default
//! scene is run as often as the iterations need (about 900 such steps a run).

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use handclasp::calib::Method;
use handclasp::run::run_scene;
use handclasp::scene::load_scene;
use handclasp::sim::StepTimer;

fn bench(c: &mut Criterion) {
    let scene = load_scene(Path::new("scenes/default.toml"), &[]).expect("scene");
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    g.bench_function("default_in_contact", |b| {
        b.iter_custom(|iters| {
            let mut timer = StepTimer::default();
            while timer.in_contact.0 < iters {
                run_scene(&scene, Method::Refined, &mut timer).expect("run");
            }
            // the mean over whole runs, scaled to the iterations asked for
            let per_step = timer.in_contact.1.as_secs_f64() / timer.in_contact.0 as f64;
            Duration::from_secs_f64(per_step * iters as f64)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
