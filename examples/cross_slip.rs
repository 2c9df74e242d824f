//! Does a sliding contact's friction point against its slip? Slides the three rigs of
//! `handclasp::sim::cross_slip` (a free rigid block, and a block on a multibody with a
//! heavy x or a heavy y stage) at a scene's physics, and prints where the slip and the
//! friction point, against Coulomb (friction against the slip) and against Rapier's
//! projection weighted by the contact's effective masses.
//!
//! `cargo run --release --example cross_slip -- [SCENE.toml] [KEY=VALUE]...`
//! (the overrides are `--set` values of `handclasp run`).

use std::path::Path;

use handclasp::scene::load_scene;
use handclasp::sim::cross_slip::{Rig, angle_between, cross_slip};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (path, sets) = match args.first() {
        Some(a) if !a.contains('=') => (a.as_str(), &args[1..]),
        _ => ("scenes/default.toml", &args[..]),
    };
    let overrides: Vec<(String, String)> =
        sets.iter().map(|a| handclasp::scene::parse_override(a).unwrap_or_else(|e| panic!("{e}"))).collect();
    let scene = load_scene(Path::new(path), &overrides).unwrap_or_else(|e| panic!("{e}"));
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let g = scene.physics.gravity.norm();
    println!("mu {mu:.3}; angles in degrees from x; the friction's off Coulomb and off the weighted projection");
    println!("     rig   push   slip  speed mm/s  friction  size/mu N  off Coulomb  off weighted");
    for rig in Rig::ALL {
        let s = cross_slip(&scene.physics, mu, rig);
        println!(
            "{:>8} {:6.1} {:6.2} {:11.2} {:9.2} {:10.3} {:12.2} {:13.2}",
            rig.name(),
            s.push_deg,
            s.slip_deg,
            s.speed_m_s * 1e3,
            s.friction_deg,
            s.friction_n / (mu * g),
            angle_between(s.friction_deg, s.coulomb_deg),
            angle_between(s.friction_deg, s.weighted_deg)
        );
    }
}
