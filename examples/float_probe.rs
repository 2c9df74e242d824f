//! Scratch: B floating in free space at home; prints joint drift.
use handclasp::scene::load_scene;
use handclasp::sim::Cell;
use std::path::Path;
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut o = Vec::new();
    for a in &args {
        let (k, v) = a.split_once('=').unwrap();
        o.push((k.to_string(), v.to_string()));
    }
    let scene = load_scene(Path::new("scenes/default.toml"), &o)?;
    let mut cell = Cell::new(&scene)?;
    for _ in 0..120 {
        cell.step().map_err(|e| anyhow::anyhow!(e))?;
    }
    cell.set_soft_float(&scene, true);
    let q0 = cell.b.q_encoder(&cell.world);
    for k in 0..480 {
        cell.step().map_err(|e| anyhow::anyhow!(e))?;
        if k % 120 == 119 {
            let q = cell.b.q_encoder(&cell.world);
            let d: Vec<String> = q.iter().zip(&q0).map(|(a, b)| format!("{:9.4}", (a - b).to_degrees())).collect();
            let t: Vec<String> = cell.b.float_torques.iter().map(|v| format!("{v:8.3}")).collect();
            println!("t {:.1}  dq (deg) {}  tau {}", (k + 1) as f64 / 240.0, d.join(" "), t.join(" "));
        }
    }
    Ok(())
}
