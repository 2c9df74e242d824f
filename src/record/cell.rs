//! A cell's recording: every robot under `world/<name>`, the pairs one after another on the
//! `sim_time` timeline (each pair's world starts at its robots' homes), the robots that stand
//! by during a pair drawn still at their homes, and at the end the clasp graph, each loop's
//! misclosure and the joint solution's bases.

use nalgebra::{Isometry3, Point3};

use super::{Layout, Recorder, RobotDrawing, WORLD, transform, v3};
use crate::calib::CellCalibration;
use crate::run::PairObserver;
use crate::scene::cell::Cell as CellFile;
use crate::sim::{Cell, Event, Observer};

/// The clasp graph's edges (`GRAPH/<gripper>-<probe>`).
pub const GRAPH: &str = "world/cell/graph";
/// The loops of the cycle basis, each with its misclosure (`LOOPS/<robots>`).
pub const LOOPS: &str = "world/cell/loops";
/// The joint solution's bases, placed through the reference's true base (`BASES/<robot>`).
pub const BASES: &str = "world/cell/joint_estimate";
/// The simulated time left between two pairs on `sim_time` (s).
pub const PAIR_GAP_S: f64 = 0.5;

/// A robot's colour, by its index in the cell.
fn color(i: usize) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 6] =
        [[80, 130, 210], [235, 120, 40], [90, 180, 110], [190, 90, 190], [200, 190, 70], [100, 190, 200]];
    PALETTE[i % PALETTE.len()]
}

/// Records a cell run.
pub struct CellRecorder {
    inner: Recorder,
    names: Vec<String>,
}

impl CellRecorder {
    /// A recorder of `cell`'s pairs.
    pub fn new(rec: rerun::RecordingStream, live: bool, cell: &CellFile) -> CellRecorder {
        let mut inner = Recorder::new(rec, live);
        // the clasp up close: every robot's tool, the contacts and the clasp points
        let mut close_up: Vec<String> = vec![];
        for r in &cell.robots {
            for model in [&r.probe, &r.gripper].into_iter().flatten() {
                for link in crate::geometry::tool_links(model) {
                    let q = format!("/{WORLD}/{}/{link}/**", r.name);
                    if !close_up.contains(&q) {
                        close_up.push(q);
                    }
                }
            }
        }
        close_up.extend(["/world/contacts/**".to_string(), "/world/clasps/**".to_string()]);
        inner.set_close_up(close_up);
        CellRecorder { inner, names: cell.robots.iter().map(|r| r.name.clone()).collect() }
    }

    fn path(name: &str) -> String {
        format!("{WORLD}/{name}")
    }

    /// Logs the clasp graph, the loops and the joint solution, then the report, and flushes.
    pub fn finish(
        mut self,
        cell: &CellFile,
        c: &CellCalibration,
        truth: &[Isometry3<f64>],
        report: &str,
    ) -> Option<String> {
        // the bases in the world: the reference's true base carries the estimates
        let world_from_reference = cell.robots[c.reference].truth.as_ref().map(|t| t.world_from_base);
        let origin = |i: usize| -> [f32; 3] {
            let x = world_from_reference.map_or(truth[i], |w| w * truth[i]);
            v3(&x.translation.vector)
        };
        let pairs = crate::cell::pair_indices(cell);
        let logged = (|| -> Result<(), Box<dyn std::error::Error>> {
            let rec = self.inner.stream();
            for (k, &(g, p)) in pairs.iter().enumerate() {
                let edge = c.edges.iter().find(|e| e.edge == k);
                let flagged = edge.is_some_and(|e| e.flagged);
                let label = match edge {
                    Some(e) => format!(
                        "{} grips {}: {} clasps, rms {:.3} mm, chi2 {:.1} on {:.1} dof{}",
                        self.names[g],
                        self.names[p],
                        e.clasps,
                        e.rms_residual_m * 1e3,
                        e.chi2,
                        e.dof,
                        if flagged { ", FLAGGED" } else { "" }
                    ),
                    None => format!("{} grips {}", self.names[g], self.names[p]),
                };
                let rgb = if flagged { [230, 60, 50] } else { [60, 200, 90] };
                rec.log_static(
                    format!("{GRAPH}/{}-{}", self.names[g], self.names[p]),
                    &rerun::LineStrips3D::new([[origin(p), origin(g)]])
                        .with_radii([0.006])
                        .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
                        .with_labels([label]),
                )?;
            }
            for l in &c.loops {
                let name = l.robots.iter().map(|&i| self.names[i].as_str()).collect::<Vec<_>>().join("-");
                // drawn a little above the bases, closed
                let mut strip: Vec<[f32; 3]> = l.robots.iter().map(|&i| origin(i)).collect();
                strip.push(origin(l.robots[0]));
                for p in &mut strip {
                    p[2] += 0.05;
                }
                let rgb = if l.consistent { [60, 200, 90] } else { [230, 60, 50] };
                rec.log_static(
                    format!("{LOOPS}/{name}"),
                    &rerun::LineStrips3D::new([strip])
                        .with_radii([0.003])
                        .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
                        .with_labels([format!(
                            "loop {name}: misclosure {:.3} mm / {:.4} deg, chi2 {:.2} (6 dof), p {:.3}: {}",
                            l.misclosure_mm,
                            l.misclosure_deg,
                            l.chi2,
                            l.p,
                            if l.consistent { "closes" } else { "DOES NOT CLOSE" }
                        )]),
                )?;
            }
            if let Some(w) = world_from_reference {
                for (i, b) in c.bases.iter().enumerate() {
                    if i == c.reference {
                        continue;
                    }
                    let path = format!("{BASES}/{}", self.names[i]);
                    rec.log_static(path.as_str(), &transform(&(w * b.reference_from_base)))?;
                    rec.log_static(format!("{path}/axes"), &rerun::TransformAxes3D::new(0.15))?;
                    let p: Point3<f64> = Point3::origin();
                    rec.log_static(
                        format!("{path}/label"),
                        &rerun::Points3D::new([v3(&p.coords)])
                            .with_radii([0.004])
                            .with_labels([format!("{}: joint solution", self.names[i])]),
                    )?;
                }
            }
            Ok(())
        })();
        if let Err(e) = logged {
            self.inner.note_error(e);
        }
        self.inner.finish(report)
    }
}

impl Observer for CellRecorder {
    fn step(&mut self, cell: &Cell) {
        self.inner.step(cell);
    }
    fn event(&mut self, cell: &Cell, event: &Event) {
        self.inner.event(cell, event);
    }
    fn wants_judgement(&self) -> bool {
        self.inner.wants_judgement()
    }
}

impl PairObserver for CellRecorder {
    fn pair(&mut self, cell: &CellFile, k: usize, scene: &crate::scene::Scene) {
        let pair = &cell.pairs[k];
        let (a, b) = (pair.probe, pair.gripper);
        let offset_s = if k == 0 { 0.0 } else { self.inner.last_time_s() + PAIR_GAP_S };
        let name = |i: usize| self.names[i].clone();
        let pair_name = format!("{}-{}", name(b), name(a));
        self.inner.next_pair(Layout {
            robots: [Self::path(&name(a)), Self::path(&name(b))],
            truth: [format!("{}/{}", super::TRUTH, name(a)), format!("{}/{}", super::TRUTH, name(b))],
            labels: [name(a), name(b)],
            colors: [color(a), color(b)],
            estimate: format!("{}/{pair_name}", super::ESTIMATE),
            errors: format!("{}/{pair_name}", super::ERRORS),
            offset_s,
            plan: (format!("world/plan/{pair_name}/targets"), None),
        });
        // the others stand still at their homes, as the testbed has them
        for (by, spec) in &scene.bystanders {
            let path = Self::path(by);
            let i = self.names.iter().position(|n| n == by).unwrap_or(0);
            let model = match spec.model() {
                Ok(m) => m,
                Err(e) => {
                    self.inner.note_error(format!("robot {by}: {e}"));
                    continue;
                }
            };
            if !self.inner.mark_drawn(&path) {
                let truth = format!("{}/{by}", super::TRUTH);
                self.inner.log_robot_geometry(
                    &RobotDrawing { path: &path, truth: &truth, label: by, color: color(i) },
                    &model,
                    None,
                    &scene.packages,
                    &spec.world_from_base,
                );
            }
            match crate::plan::RobotGeometry::new(by, &model, &scene.packages, spec.collision) {
                Ok(g) => {
                    let q = crate::sim::bystander_joints(spec, &scene.sensors);
                    let links: Vec<(String, Isometry3<f64>)> =
                        g.link_poses(&q, 0.0).into_iter().map(|(n, x)| (n, spec.world_from_base * x)).collect();
                    self.inner.log_still(&path, &links);
                }
                Err(e) => self.inner.note_error(format!("robot {by}: {e}")),
            }
        }
    }
}
