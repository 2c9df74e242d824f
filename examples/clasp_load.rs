//! Traces the scene's first clasp under a force ramp on B's gripper along one clasp axis:
//! every 0.5 s the load, the probe in the clasp frame and the contacts' sliding.
//!
//! `cargo run --release --example clasp_load -- SCENE.toml X Y Z FORCE_N RAMP_S HOLD_S [KEY=VALUE]...`
//! (`CLASP_LOAD_EVERY=S` prints every S seconds instead of 0.5; `CLASP_LOAD_CONTACTS=1` adds
//! each contact's point and force)

use std::path::Path;

use handclasp::scene::load_scene;
use handclasp::validate::clasp_under_load;
use nalgebra::Vector3;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 7 {
        eprintln!("usage: clasp_load SCENE.toml X Y Z FORCE_N RAMP_S HOLD_S [KEY=VALUE]...");
        std::process::exit(2);
    }
    let num = |i: usize| args[i].parse::<f64>().unwrap_or_else(|e| panic!("argument {}: {e}", i + 1));
    let overrides: Vec<(String, String)> =
        args[7..].iter().map(|a| handclasp::scene::parse_override(a).unwrap_or_else(|e| panic!("{e}"))).collect();
    let scene = load_scene(Path::new(&args[0]), &overrides).unwrap_or_else(|e| panic!("{e}"));
    let dir = Vector3::new(num(1), num(2), num(3));
    let samples = clasp_under_load(&handclasp::validate::ValidateSettings::of(&scene), dir, num(4), num(5), num(6))
        .unwrap_or_else(|e| panic!("{e}"));
    let every = std::env::var("CLASP_LOAD_EVERY").ok().and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.5);
    let mut next = 0.0;
    for s in &samples {
        if s.t_s + 1e-9 >= next {
            let p = s.probe_in_clasp_m * 1e3;
            println!(
                "t {:6.2} s  load {:7.3} N  probe in clasp (mm) {:8.4} {:8.4} {:8.4}  on fingers {:8.4} mm  slid {:8.4} mm  turned {:7.3} mrad",
                s.t_s,
                s.load_n,
                p.x,
                p.y,
                p.z,
                s.probe_on_fingers_m.iter().map(|v| v.norm()).sum::<f64>() / s.probe_on_fingers_m.len().max(1) as f64
                    * 1e3,
                s.slid_m * 1e3,
                s.clasp_turn_rad.norm() * 1e3
            );
            if std::env::var_os("CLASP_LOAD_CONTACTS").is_some() {
                for (at, f) in &s.contacts {
                    let a = at * 1e3;
                    println!(
                        "           contact at {:8.3} {:8.3} {:8.3} mm  force on probe {:8.3} {:8.3} {:8.3} N",
                        a.x, a.y, a.z, f.x, f.y, f.z
                    );
                }
            }
            next += every;
        }
    }
}
