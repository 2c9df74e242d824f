//! Campaign throughput: `cargo bench --bench stress`.
//!
//! Four trials of the default scene (all 12 clasps each), run with 1 and with 2 jobs; the
//! throughput is trials per second (x 60 for trials per minute). Each iteration writes a
//! fresh campaign folder, so nothing is resumed.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handclasp::stress::{Campaign, Sweep, run_campaign};

fn bench(c: &mut Criterion) {
    let scene = std::path::Path::new("scenes/default.toml");
    let s = handclasp::scene::load_scene(scene, &[]).expect("scene");
    let files = s.files();
    let sweeps = vec![Sweep::parse("controller.grip_force_n=8:8:1").expect("sweep")];
    let campaign = Campaign::define(scene, s.name, s.seed, &files, vec![], sweeps, 4).expect("campaign");
    let mut g = c.benchmark_group("stress");
    g.sample_size(10);
    g.throughput(Throughput::Elements(4));
    for jobs in [1usize, 2] {
        g.bench_function(format!("default_4_trials_jobs_{jobs}"), |b| {
            b.iter(|| {
                let dir = std::env::temp_dir().join(format!("handclasp-bench-stress-{}-{jobs}", std::process::id()));
                let _ = std::fs::remove_dir_all(&dir);
                let t =
                    run_campaign(&campaign, &dir, jobs, None, &mut handclasp::stress::NoProgress).expect("campaign");
                let _ = std::fs::remove_dir_all(&dir);
                t
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
