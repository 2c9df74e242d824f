//! Recording overhead: `cargo bench --bench record`.
//!
//! The default scene end to end without a recording and with one written to a `.rrd`
//! file (target: the recording adds less than 30%).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use handclasp::calib::Method;
use handclasp::record::{Recorder, Sink, open};
use handclasp::report::run_report;
use handclasp::run::run_scene;
use handclasp::scene::load_scene;
use handclasp::sim::NoObserver;

fn bench(c: &mut Criterion) {
    let scene = load_scene(Path::new("scenes/default.toml"), &[]).expect("default scene");
    let rrd = std::env::temp_dir().join(format!("handclasp-bench-{}.rrd", std::process::id()));
    let mut g = c.benchmark_group("record");
    g.sample_size(10);
    g.bench_function("default_scene_plain", |b| {
        b.iter(|| run_scene(&scene, Method::Refined, &mut NoObserver).expect("run"))
    });
    g.bench_function("default_scene_rrd", |b| {
        b.iter(|| {
            let mut rec = Recorder::new(open(&Sink::File(rrd.clone())).expect("sink"), false);
            let r = run_scene(&scene, Method::Refined, &mut rec).expect("run");
            assert!(rec.finish(&run_report(&handclasp::run::RunSettings::of(&scene), &r)).is_none());
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&rrd);
}

criterion_group!(benches, bench);
criterion_main!(benches);
