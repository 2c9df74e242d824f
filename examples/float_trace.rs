//! Traces where the probe sits in B's gripper while B floats, every 0.25 s, clasp by clasp:
//! the tool behind the "Rapier's friction creeps" paragraph of the README.
//!
//! `cargo run --release --example float_trace -- SCENE.toml [KEY=VALUE]...`
//! (the overrides are `--set` values of `handclasp run`). With `FLOAT_TRACE_CONTACTS=1` it
//! also prints each finger contact (point in the clasp frame, force) and every touching
//! collider pair; with `FLOAT_TRACE_JOINTS=1`, B's encoder-side joints and float torques.

use std::path::Path;

use handclasp::plan::plan_all;
use handclasp::scene::{load_scene, parse_override};
use handclasp::sim::{Cell, Event, Observer, run_clasps};

/// Prints the probe centre in B's clasp frame (mm) at every quarter second of each float.
#[derive(Default)]
struct Trace {
    start_s: Option<f64>,
    printed: usize,
    clasp: usize,
}

impl Observer for Trace {
    fn step(&mut self, cell: &Cell) {
        if !cell.b().floating() {
            self.start_s = None;
            return;
        }
        let start = *self.start_s.get_or_insert(cell.time_s());
        let t = cell.time_s() - start;
        if t + 1e-9 >= 0.25 * self.printed as f64 {
            let tcp = cell.b().tcp_world(cell.physics());
            let probe = cell.a().tcp_world(cell.physics()).translation.vector;
            let p = tcp.rotation.inverse() * (probe - tcp.translation.vector) * 1e3;
            println!(
                "clasp {:>2}  t {t:5.2} s  probe in clasp frame (mm) {:9.3} {:9.3} {:9.3}",
                self.clasp + 1,
                p.x,
                p.y,
                p.z
            );
            if std::env::var_os("FLOAT_TRACE_CONTACTS").is_some() {
                let name = |h: rapier3d::prelude::ColliderHandle| {
                    let body = cell.physics().colliders.get(h).and_then(|c| c.parent());
                    [cell.a(), cell.b()]
                        .iter()
                        .find_map(|r| {
                            r.sim
                                .bodies
                                .iter()
                                .find(|(_, b)| Some(**b) == body)
                                .map(|(n, _)| format!("{} {n}", r.sim.label))
                        })
                        .unwrap_or_else(|| "?".into())
                };
                for f in cell.b().fingers() {
                    let x = cell.b().sim.coord(cell.physics(), &f.dof);
                    println!(
                        "           finger {} at {:.4} mm, target {:.4} mm, spring force {:.3} N",
                        f.name,
                        x * 1e3,
                        f.applied_target() * 1e3,
                        f.stiffness * (f.applied_target() - x)
                    );
                }
                for (at, imp) in cell.grip_contacts() {
                    let q = tcp.rotation.inverse() * (at - tcp.translation.vector) * 1e3;
                    let f = tcp.rotation.inverse() * imp * 240.0;
                    println!(
                        "           grip contact at {:8.3} {:8.3} {:8.3} mm  force {:7.3} {:7.3} {:7.3} N",
                        q.x, q.y, q.z, f.x, f.y, f.z
                    );
                }
                for p in cell.physics().narrow_phase.contact_pairs() {
                    if let Some((_, c)) = p.find_deepest_contact()
                        && c.dist <= 2e-4
                    {
                        println!(
                            "           contact {} - {} dist {:.3} mm",
                            name(p.collider1),
                            name(p.collider2),
                            c.dist * 1e3
                        );
                    }
                }
            }
            if std::env::var_os("FLOAT_TRACE_JOINTS").is_some() {
                let q: Vec<String> =
                    cell.b().q_encoder(cell.physics()).iter().map(|v| format!("{:9.4}", v.to_degrees())).collect();
                let t: Vec<String> = cell.b().float_torques().iter().map(|v| format!("{v:8.3}")).collect();
                println!("           B joints (deg) {}   float torques (N m) {}", q.join(" "), t.join(" "));
            }
            self.printed += 1;
        }
    }
    fn event(&mut self, _cell: &Cell, event: &Event) {
        match event {
            Event::Started { k, .. } => *self = Trace { clasp: *k, ..Trace::default() },
            Event::Failed(failure) => println!("clasp {:>2}  failed: {}", failure.clasp, failure.message),
            _ => {}
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(scene_path) = args.first() else {
        anyhow::bail!("usage: float_trace SCENE.toml [KEY=VALUE]...");
    };
    let overrides =
        args[1..].iter().map(|a| parse_override(a)).collect::<Result<Vec<_>, _>>().map_err(anyhow::Error::msg)?;
    let scene = load_scene(Path::new(scene_path), &overrides)?;
    let mut cell = Cell::new(&handclasp::sim::SimSettings::of(&scene))?;
    let plans =
        plan_all(&cell.a().nominal, &cell.b().nominal, &scene.plan_settings()).map_err(|e| scene.plan_error(e))?;
    let mut trace = Trace::default();
    if let Err(f) = run_clasps(&mut cell, &handclasp::sim::SimSettings::of(&scene), &plans, &mut trace) {
        anyhow::bail!("clasp {}: {}", f.clasp, f.message);
    }
    Ok(())
}
