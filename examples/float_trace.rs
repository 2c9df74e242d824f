//! Traces where the probe sits in B's gripper while B floats, every 0.25 s, clasp by clasp:
//! the tool behind the "Rapier's friction creeps" paragraph of the README.
//!
//! `cargo run --release --example float_trace -- SCENE.toml [KEY=VALUE]...`
//! (the overrides are `--set` values of `handclasp run`).

use std::path::Path;

use handclasp::scene::load_scene;
use handclasp::sim::{Cell, ClaspFailure, Observer, plan_all, run_clasps};

/// Prints the probe centre in B's clasp frame (mm) at every quarter second of each float.
#[derive(Default)]
struct Trace {
    start_s: Option<f64>,
    printed: usize,
    clasp: usize,
}

impl Observer for Trace {
    fn step(&mut self, cell: &Cell) {
        if !cell.b.gain_scale.iter().any(|g| g.0 < 1.0) {
            self.start_s = None;
            return;
        }
        let start = *self.start_s.get_or_insert(cell.time_s);
        let t = cell.time_s - start;
        if t + 1e-9 >= 0.25 * self.printed as f64 {
            let tcp = cell.b.tcp_world(&cell.world);
            let probe = cell.a.tcp_world(&cell.world).translation.vector;
            let p = tcp.rotation.inverse() * (probe - tcp.translation.vector) * 1e3;
            println!(
                "clasp {:>2}  t {t:5.2} s  probe in clasp frame (mm) {:9.3} {:9.3} {:9.3}",
                self.clasp + 1,
                p.x,
                p.y,
                p.z
            );
            self.printed += 1;
        }
    }
    fn progress(&mut self, k: usize, _n: usize) {
        *self = Trace { clasp: k, ..Trace::default() };
    }
    fn failed(&mut self, failure: &ClaspFailure) {
        println!("clasp {:>2}  failed: {}", failure.clasp, failure.message);
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(scene_path) = args.first() else {
        anyhow::bail!("usage: float_trace SCENE.toml [KEY=VALUE]...");
    };
    let mut overrides = Vec::new();
    for a in &args[1..] {
        let Some((k, v)) = a.split_once('=') else {
            anyhow::bail!("`{a}`: expected KEY=VALUE");
        };
        overrides.push((k.to_string(), v.to_string()));
    }
    let scene = load_scene(Path::new(scene_path), &overrides)?;
    let mut cell = Cell::new(&scene)?;
    let plans = plan_all(&cell, &scene)?;
    let mut trace = Trace::default();
    if let Err(f) = run_clasps(&mut cell, &scene, &plans, &mut trace) {
        anyhow::bail!("clasp {}: {}", f.clasp, f.message);
    }
    Ok(())
}
