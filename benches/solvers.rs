//! Solver timings: `cargo bench --bench solvers`.
//!
//! `estimate/<method>/<N>` times the bare estimator (what the targets are about:
//! closed forms under 5 us at N = 12 and under 5 ms at N = 100000); `calibrate/<method>/<N>`
//! adds the diagnostics every user-facing solve returns (residuals, MAD scale, conditioning,
//! covariance, Cramér–Rao bound).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use handclasp::calib::{CalibOptions, ClaspPair, Method, calibrate, estimate};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn pairs(n: usize) -> Vec<ClaspPair> {
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let truth =
        Isometry3::from_parts(Translation3::new(1.2, 0.1, 0.0), UnitQuaternion::from_euler_angles(0.01, 0.02, 2.5));
    (0..n)
        .map(|k| {
            let a = Point3::new(rng.random_range(0.2..0.8), rng.random_range(-0.3..0.3), rng.random_range(0.1..0.7));
            let mut b = truth.inverse_transform_point(&a);
            b.x += 1e-4 * (rng.random::<f64>() - 0.5);
            ClaspPair::new(k.to_string(), a, b)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for n in [4usize, 12, 1000, 100_000] {
        let p = pairs(n);
        let mut g = c.benchmark_group(format!("estimate/{n}"));
        if n >= 1000 {
            g.sample_size(20);
        }
        for m in Method::ALL {
            let opt = CalibOptions::with_method(m);
            g.bench_with_input(BenchmarkId::from_parameter(m.name()), &p, |b, p| b.iter(|| estimate(p, &opt).unwrap()));
        }
        g.finish();
        let mut g = c.benchmark_group(format!("calibrate/{n}"));
        if n >= 1000 {
            g.sample_size(10);
        }
        for m in Method::ALL {
            let opt = CalibOptions::with_method(m);
            g.bench_with_input(BenchmarkId::from_parameter(m.name()), &p, |b, p| {
                b.iter(|| calibrate(p, &opt).unwrap())
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
