//! Wall time of the testbed's physics steps on a scene, as JSON: every step, and the steps
//! while a clasp is closed (the two arms in contact); with the whole run's wall time and
//! clasps. `benches/mujoco/compare.sh` sets it beside a MuJoCo cell making the same clasps.
//!
//! `cargo run --release --example step_timing -- SCENE.toml [KEY=VALUE]...`

use std::path::Path;
use std::time::Instant;

use handclasp::calib::Method;
use handclasp::run::run_scene;
use handclasp::scene::{load_scene, parse_override};
use handclasp::sim::StepTimer;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: step_timing SCENE.toml [KEY=VALUE]...");
        std::process::exit(2);
    };
    let overrides = args[1..].iter().map(|a| parse_override(a)).collect::<Result<Vec<_>, _>>().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2);
    });
    let scene = match load_scene(Path::new(path), &overrides) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut timer = StepTimer::default();
    let start = Instant::now();
    let run = match run_scene(&scene, Method::Refined, &mut timer) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let clasps = run.sim.plans.len();
    println!(
        "{}",
        serde_json::json!({
            "scene": scene.name,
            "dt_s": scene.physics.dt_s,
            "clasps": clasps,
            "read": run.sim.records.len(),
            "steps": run.sim.steps,
            "sim_time_s": run.sim.sim_time_s,
            "wall_s": wall,
            "wall_per_clasp_s": wall / clasps.max(1) as f64,
            "step_us": timer.all_us(),
            "contact_steps": timer.in_contact.0,
            "step_in_contact_us": timer.in_contact_us(),
        })
    );
}
