//! Scratch: B floating free of contact, a force at its clasp centre; how far the TCP moves and turns.
use handclasp::plan::plan_all;
use handclasp::scene::{Pushed, load_scene};
use handclasp::sim::Cell;
use nalgebra::Vector3;
use std::path::Path;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let overrides: Vec<(String, String)> = args.iter().map(|a| handclasp::scene::parse_override(a).unwrap()).collect();
    let scene = load_scene(Path::new("scenes/default.toml"), &overrides).unwrap();
    let mut cell = Cell::new(&scene).unwrap();
    let plans = plan_all(&cell.a.nominal, &cell.b.nominal, &scene).unwrap();
    let q = plans[0].q_b_standoff.clone();
    let phys: Vec<f64> = q.iter().zip(&cell.b.zero_offsets).map(|(a, o)| a - o).collect();
    cell.b.sim.set_chain_q(&mut cell.world, &phys);
    cell.b.set_command(&q);
    for _ in 0..120 {
        cell.step().unwrap();
    }
    cell.set_soft_float(&scene.controller, true);
    for _ in 0..240 {
        cell.step().unwrap();
    }
    let t0 = cell.b.tcp_world(&cell.world);
    let dir = t0.rotation * Vector3::y();
    let f: f64 = std::env::var("F").map(|v| v.parse().unwrap()).unwrap_or(0.5);
    cell.set_load(Some((Pushed::Gripper, dir * f, Vector3::zeros())));
    for k in 0..2400 {
        cell.step().unwrap();
        if k % 240 == 0 {
            let t = cell.b.tcp_world(&cell.world);
            let d = t0.rotation.inverse() * (t.translation.vector - t0.translation.vector) * 1e3;
            let r = (t.rotation * t0.rotation.inverse()).scaled_axis() * 1e3;
            println!(
                "t {:.1}  moved (mm, clasp frame) {:7.3} {:7.3} {:7.3}  turned (mrad) {:7.3} {:7.3} {:7.3}",
                k as f64 / 240.0,
                d.x,
                d.y,
                d.z,
                r.x,
                r.y,
                r.z
            );
        }
    }
}
