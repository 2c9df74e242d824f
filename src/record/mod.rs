//! Rerun recordings of a scene run: the only module that knows Rerun.
//!
//! Entity paths and the application id are constants here. Timelines: `sim_time` (seconds
//! of simulated time, decimated to [`RATE_HZ`]) for the moving cell, and `clasp` (the clasp
//! index) for per-clasp results and the running calibration.
//!
//! Geometry is logged from the URDF collision primitives (box, cylinder, sphere, capsule),
//! each as a static child of its link's entity. A link with collision meshes is drawn by its
//! visual meshes (`Asset3D`, found as the testbed finds meshes: `package://`, `file://`,
//! relative) where Rerun shows them all (STL, OBJ, glTF), else by its collision meshes, said
//! once per robot in the log (a Collada visual, a visual file not shipped). (Rerun's own URDF
//! importer needs the heavy `importers` feature and a file per robot, while our robots are
//! built by attaching tools in memory.)

mod blueprint;
mod campaign;
mod cell;
mod geometry;
mod paths;

use nalgebra::{Isometry3, Point3, Vector3};
use rerun::RecordingStream;

use crate::output::OutputError;
use crate::plan::{ClaspPlan, Prediction};
use crate::sim::{Cell, ClaspFailure, ClaspRecord, Event, FailureKind, Judgement, Observer, Which};
pub use campaign::record_campaign;
pub use cell::CellRecorder;
pub use paths::*;

fn v3(p: &Vector3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

fn transform(x: &Isometry3<f64>) -> rerun::Transform3D {
    let q = x.rotation;
    rerun::Transform3D::from_translation_rotation(
        v3(&x.translation.vector),
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

/// Where one pair's entities go: a two-robot scene's fixed paths, or a cell's by robot name.
#[derive(Debug, Clone)]
pub struct Layout {
    /// A's and B's link entities.
    pub robots: [String; 2],
    /// A's and B's true base frames.
    pub truth: [String; 2],
    /// A's and B's labels in the log.
    pub labels: [String; 2],
    /// A's and B's colours (RGB).
    pub colors: [[u8; 3]; 2],
    /// Each method's running estimate of B's base.
    pub estimate: String,
    /// The calibration error series.
    pub errors: String,
    /// Added to the pair's simulated time on the `sim_time` timeline (s).
    pub offset_s: f64,
    /// The planned probe centres, and B's predicted base uncertainty (none in a cell, where
    /// every pair's would crowd the view).
    pub plan: (String, Option<String>),
}

impl Default for Layout {
    fn default() -> Layout {
        Layout {
            robots: [ROBOT_A.into(), ROBOT_B.into()],
            truth: [format!("{TRUTH}/base_a"), format!("{TRUTH}/base_b")],
            labels: ["A".into(), "B".into()],
            colors: [[80, 130, 210], [235, 120, 40]],
            estimate: ESTIMATE.into(),
            errors: ERRORS.into(),
            offset_s: 0.0,
            plan: (PLAN_TARGETS.into(), Some(PLAN_ELLIPSOID.into())),
        }
    }
}

fn side(which: Which) -> usize {
    match which {
        Which::A => 0,
        Which::B => 1,
    }
}

/// How one robot is drawn: its link entities, its true base frame's entity, its label in the
/// log and its colour.
pub struct RobotDrawing<'a> {
    /// Its link entities' root.
    pub path: &'a str,
    /// Its true base frame's entity.
    pub truth: &'a str,
    /// Its label in the log.
    pub label: &'a str,
    /// Its colour (RGB).
    pub color: [u8; 3],
}

/// A link's visual mesh: its index, origin, file and scale.
type VisualMesh = (usize, Isometry3<f64>, std::path::PathBuf, Option<[f64; 3]>);

/// Times, translations and rotations of one entity's buffered poses.
type PoseSeries = (Vec<f64>, Vec<[f32; 3]>, Vec<rerun::Quaternion>);

/// Records a run into a Rerun stream.
pub struct Recorder {
    rec: RecordingStream,
    /// Log the cell every this many steps (0 until the first step).
    every: u64,
    clasps: Vec<ClaspRecord>,
    error: Option<String>,
    /// Log each frame at once (a live viewer) or buffer columns and send them at each clasp
    /// and at the end (a file: one chunk per entity and clasp instead of one per frame).
    live: bool,
    poses: std::collections::BTreeMap<String, PoseSeries>,
    scalars: std::collections::BTreeMap<String, (Vec<f64>, Vec<f64>)>,
    points: std::collections::BTreeMap<String, (Vec<f64>, Vec<[f32; 3]>)>,
    /// Whether the last logged frame had contacts (an empty frame is logged once, to clear).
    had_contacts: bool,
    /// Simulated time of the first clasp's readings (s), where the viewer opens.
    first_clasp_s: Option<f64>,
    /// Where this pair's entities go.
    layout: Layout,
    /// Robot entities whose geometry is logged (a cell's robot takes part in several pairs).
    drawn: std::collections::HashSet<String>,
    /// The last logged time on `sim_time` (s).
    last_s: f64,
    /// What the close-up view shows (entity path queries).
    close_up: Vec<String>,
}

impl Recorder {
    /// A recorder on `rec`; the static geometry is logged at the first step.
    pub fn new(rec: RecordingStream, live: bool) -> Recorder {
        Recorder {
            rec,
            every: 0,
            clasps: Vec::new(),
            error: None,
            live,
            poses: Default::default(),
            scalars: Default::default(),
            points: Default::default(),
            had_contacts: false,
            first_clasp_s: None,
            layout: Layout::default(),
            drawn: Default::default(),
            last_s: 0.0,
            close_up: [
                "/world/b/gripper_mount/**",
                "/world/b/finger_1/**",
                "/world/b/finger_2/**",
                "/world/a/probe_tcp/**",
                "/world/a/probe_mount/**",
                "/world/contacts/**",
                "/world/clasps/**",
            ]
            .map(String::from)
            .to_vec(),
        }
    }

    /// The next pair of a cell goes to `layout`: its robots' geometry is logged at its first
    /// step (where not logged before), its time runs on from `layout.offset_s`.
    pub fn next_pair(&mut self, layout: Layout) {
        self.send_buffered();
        self.every = 0;
        self.had_contacts = false;
        self.layout = layout;
    }

    /// What the close-up view of the clasp shows (entity path queries).
    pub fn set_close_up(&mut self, contents: Vec<String>) {
        self.close_up = contents;
    }

    /// The last time logged on `sim_time`, the pair's offset included (s).
    pub fn last_time_s(&self) -> f64 {
        self.last_s
    }

    /// The recording stream (a cell's own entities are logged beside the pairs').
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Notes a logging error (the first is kept).
    pub fn note_error(&mut self, e: impl std::fmt::Display) {
        if self.error.is_none() {
            self.error = Some(e.to_string());
        }
    }

    /// Whether the geometry at robot entity `path` is logged, and from now on it is.
    pub fn mark_drawn(&mut self, path: &str) -> bool {
        !self.drawn.insert(path.to_string())
    }

    fn send_buffered(&mut self) {
        let poses = std::mem::take(&mut self.poses);
        let scalars = std::mem::take(&mut self.scalars);
        let points = std::mem::take(&mut self.points);
        self.try_log(|rec| {
            for (path, (times, p)) in points {
                let cols = rerun::Points3D::update_fields().with_positions(p).columns_of_unit_batches()?;
                rec.send_columns(path.as_str(), [rerun::log::TimeColumn::new_duration_secs("sim_time", times)], cols)?;
                let style = if path.ends_with("commanded") {
                    rerun::Points3D::update_fields()
                        .with_radii([0.004])
                        .with_colors([rerun::Color::from_rgb(240, 240, 60)])
                } else {
                    rerun::Points3D::update_fields()
                        .with_radii([0.003])
                        .with_colors([rerun::Color::from_rgb(60, 220, 90)])
                };
                rec.log_static(path.as_str(), &style)?;
            }
            for (path, (times, trans, quats)) in poses {
                let cols = rerun::Transform3D::update_fields()
                    .with_many_translation(trans)
                    .with_many_quaternion(quats)
                    .columns_of_unit_batches()?;
                rec.send_columns(path.as_str(), [rerun::log::TimeColumn::new_duration_secs("sim_time", times)], cols)?;
            }
            for (path, (times, values)) in scalars {
                let cols = rerun::Scalars::update_fields().with_scalars(values).columns_of_unit_batches()?;
                rec.send_columns(path.as_str(), [rerun::log::TimeColumn::new_duration_secs("sim_time", times)], cols)?;
            }
            Ok(())
        });
    }

    fn start(&mut self, cell: &Cell) {
        let dt = cell.physics().integration_parameters.dt as f64;
        self.every = ((1.0 / RATE_HZ) / dt).round().max(1.0) as u64;
        self.try_log(|rec| {
            rec.log_static(WORLD, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
            rec.log_static(ORIGIN, &rerun::TransformAxes3D::new(0.3))?;
            Ok(())
        });
        for which in [Which::A, Which::B] {
            if !self.mark_drawn(&self.layout.robots[side(which)].clone()) {
                self.log_geometry(cell, which);
            } else {
                let x = cell.robot(which).sim.world_from_base;
                let path = self.layout.truth[side(which)].clone();
                self.try_log(|rec| Ok(rec.log_static(path.as_str(), &transform(&x))?));
            }
        }
    }

    /// The first logging error, if any (logging never stops the run).
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn try_log(&mut self, f: impl FnOnce(&RecordingStream) -> Result<(), Box<dyn std::error::Error>>) {
        if let Err(e) = f(&self.rec)
            && self.error.is_none()
        {
            self.error = Some(e.to_string());
        }
    }

    fn log_geometry(&mut self, cell: &Cell, which: Which) {
        let robot = cell.robot(which);
        let i = side(which);
        let (path, truth, label) =
            (self.layout.robots[i].clone(), self.layout.truth[i].clone(), self.layout.labels[i].clone());
        let bodies: std::collections::HashSet<String> = robot.sim.bodies.keys().cloned().collect();
        let packages = cell.packages().clone();
        self.log_robot_geometry(
            &RobotDrawing { path: &path, truth: &truth, label: &label, color: self.layout.colors[i] },
            &robot.truth,
            Some(&bodies),
            &packages,
            &robot.sim.world_from_base,
        );
    }

    /// Logs link poses of a robot standing still (a cell's bystander) at the pair's start.
    pub fn log_still(&mut self, path: &str, links: &[(String, Isometry3<f64>)]) {
        let t = self.layout.offset_s;
        let poses: Vec<(String, Isometry3<f64>)> = links.iter().map(|(n, x)| (format!("{path}/{n}"), *x)).collect();
        self.try_log(|rec| {
            rec.set_duration_secs("sim_time", t);
            for (p, x) in &poses {
                rec.log(p.as_str(), &transform(x))?;
            }
            Ok(())
        });
    }

    fn log_cell(&mut self, cell: &Cell) {
        let t = cell.time_s() + self.layout.offset_s;
        self.last_s = t;
        let mut poses = Vec::new();
        for which in [Which::A, Which::B] {
            let robot = cell.robot(which);
            for name in robot.sim.bodies.keys() {
                if let Some(x) = robot.sim.link_pose(cell.physics(), name) {
                    poses.push((format!("{}/{name}", self.layout.robots[side(which)]), x));
                }
            }
        }
        // the close-up view's origin rides on B's clasp centre
        poses.push((CLASP_FOLLOW.to_string(), cell.b().tcp_world(cell.physics())));
        poses.sort_by(|a, b| a.0.cmp(&b.0));
        let fingers: Vec<(String, f64)> = cell
            .b()
            .fingers()
            .iter()
            .map(|f| (format!("{FINGERS}/{}", f.name), cell.b().sim.coord(cell.physics(), &f.dof) * 1e3))
            .collect();
        let contacts = cell.grip_contacts();
        let dt = cell.physics().integration_parameters.dt as f64;
        let tcp: Vec<(String, [f32; 3], [f32; 3])> = [Which::A, Which::B]
            .iter()
            .map(|w| {
                let r = cell.robot(*w);
                let commanded = r.sim.world_from_base * r.nominal.chain.base_from_tip(r.command());
                let actual = r.tcp_world(cell.physics());
                (
                    format!("{TCP}/{}", if *w == Which::A { "a" } else { "b" }),
                    v3(&commanded.translation.vector),
                    v3(&actual.translation.vector),
                )
            })
            .collect();
        if !self.live {
            for (path, x) in &poses {
                let e = self.poses.entry(path.clone()).or_default();
                let q = x.rotation;
                e.0.push(t);
                e.1.push(v3(&x.translation.vector));
                e.2.push(rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]));
            }
            for (path, v) in &fingers {
                let e = self.scalars.entry(path.clone()).or_default();
                e.0.push(t);
                e.1.push(*v);
            }
        }
        let (live, had_contacts) = (self.live, self.had_contacts);
        self.try_log(|rec| {
            rec.set_duration_secs("sim_time", t);
            if live {
                for (path, x) in &poses {
                    rec.log(path.as_str(), &transform(x))?;
                }
                for (path, v) in &fingers {
                    rec.log(path.as_str(), &rerun::Scalars::single(*v))?;
                }
            }
            if !contacts.is_empty() || had_contacts {
                let points: Vec<[f32; 3]> = contacts.iter().map(|(p, _)| v3(p)).collect();
                // impulse over the step is the force; 1 cm per N
                let arrows: Vec<[f32; 3]> = contacts.iter().map(|(_, j)| v3(&(j / dt * 0.01))).collect();
                rec.log(CONTACTS, &rerun::Points3D::new(points.clone()).with_radii([0.002]))?;
                rec.log(
                    CONTACT_FORCES,
                    &rerun::Arrows3D::from_vectors(arrows).with_origins(points).with_labels(["force, 1 cm per N"]),
                )?;
            }
            if live {
                for (path, c, a) in &tcp {
                    rec.log(format!("{path}/commanded"), &rerun::Points3D::new([*c]).with_radii([0.004]))?;
                    rec.log(format!("{path}/actual"), &rerun::Points3D::new([*a]).with_radii([0.003]))?;
                }
            }
            Ok(())
        });
        self.had_contacts = !contacts.is_empty();
        if !self.live {
            for (path, c, a) in tcp {
                for (suffix, p) in [("commanded", c), ("actual", a)] {
                    let e = self.points.entry(format!("{path}/{suffix}")).or_default();
                    e.0.push(t);
                    e.1.push(p);
                }
            }
        }
    }

    /// Logs the final report and the default blueprint, and flushes.
    pub fn finish(mut self, report: &str) -> Option<String> {
        self.send_buffered();
        let first_clasp_s = self.first_clasp_s;
        let close_up = std::mem::take(&mut self.close_up);
        let report = report.to_string();
        self.try_log(|rec| {
            rec.log_static(REPORT, &rerun::TextDocument::from_markdown(format!("```\n{report}\n```")))?;
            blueprint::blueprint(first_clasp_s, &close_up)
                .send(rec, rerun::blueprint::BlueprintActivation::default())?;
            rec.flush_blocking()?;
            Ok(())
        });
        self.error
    }
}

impl Recorder {
    /// The planned probe centres (static, labelled by clasp) and the predicted 1-sigma
    /// ellipsoid of B's base origin, at B's nominal base and magnified [`ELLIPSOID_SCALE`]
    /// times to be seen in a 1 m cell.
    fn planned(&mut self, cell: &Cell, plans: &[ClaspPlan], nominal: &Isometry3<f64>, prediction: Option<&Prediction>) {
        let world_from_a = cell.a().sim.world_from_base;
        let points: Vec<[f32; 3]> = plans.iter().map(|p| v3(&(world_from_a * p.target_in_a).coords)).collect();
        let labels: Vec<String> = plans.iter().map(|p| p.id.clone()).collect();
        let centre = world_from_a * Point3::from(nominal.translation.vector);
        let (targets, ellipsoid) = self.layout.plan.clone();
        self.try_log(|rec| {
            rec.log_static(targets.as_str(), &rerun::Points3D::new(points).with_radii([0.006]).with_labels(labels))?;
            if let (Some(p), Some(ellipsoid)) = (prediction, ellipsoid) {
                let c = p.noise + p.clasp_offset + p.model_error;
                let t = world_from_a.rotation.to_rotation_matrix().into_inner()
                    * c.fixed_view::<3, 3>(3, 3).into_owned()
                    * world_from_a.rotation.to_rotation_matrix().into_inner().transpose();
                let e = nalgebra::SymmetricEigen::new(t);
                let mut axes = e.eigenvectors;
                if axes.determinant() < 0.0 {
                    axes.column_mut(2).neg_mut();
                }
                let q = nalgebra::UnitQuaternion::from_matrix(&axes);
                let half: [f32; 3] =
                    std::array::from_fn(|i| (e.eigenvalues[i].max(0.0).sqrt() * ELLIPSOID_SCALE) as f32);
                let s = p.total_1sigma();
                rec.log_static(
                    ellipsoid.as_str(),
                    &rerun::Ellipsoids3D::from_centers_and_half_sizes([v3(&centre.coords)], [half])
                        .with_quaternions([rerun::Quaternion::from_xyzw([
                            q.i as f32, q.j as f32, q.k as f32, q.w as f32,
                        ])])
                        .with_labels([format!(
                            "predicted 1-sigma of B's base, x{ELLIPSOID_SCALE:.0}: {:.3} mm, {:.4} deg",
                            s.translation_rss_mm, s.rotation_rss_deg
                        )]),
                )?;
            }
            Ok(())
        });
    }

    fn clasp(&mut self, cell: &Cell, record: &ClaspRecord) {
        // hand the buffered columns to the sink clasp by clasp, so its encoder thread works
        // while the simulation goes on instead of all at the end
        self.send_buffered();
        self.first_clasp_s.get_or_insert(cell.time_s() + self.layout.offset_s);
        self.clasps.push(record.clone());
        let k = self.clasps.len() as i64;
        let probes: Vec<[f32; 3]> = self.clasps.iter().map(|c| v3(&c.truth.probe_world.coords)).collect();
        let centres: Vec<[f32; 3]> = self.clasps.iter().map(|c| v3(&c.truth.clasp_world.coords)).collect();
        let arrows: Vec<[f32; 3]> =
            self.clasps.iter().map(|c| v3(&(c.truth.misalignment_m * MISALIGNMENT_SCALE as f64))).collect();
        let labels: Vec<String> = self
            .clasps
            .iter()
            .map(|c| format!("{} x{MISALIGNMENT_SCALE}: {:.3} mm", c.id, c.truth.misalignment_m.norm() * 1e3))
            .collect();
        self.try_log(|rec| {
            rec.set_time_sequence("clasp", k);
            rec.log(PROBES_TRUE, &rerun::Points3D::new(probes.clone()).with_radii([0.003]))?;
            rec.log(CLASP_CENTRES_TRUE, &rerun::Points3D::new(centres).with_radii([0.002]))?;
            rec.log(MISALIGNMENT, &rerun::Arrows3D::from_vectors(arrows).with_origins(probes).with_labels(labels))?;
            let t = &record.truth;
            for (name, mm) in [
                ("misalignment_mm", t.misalignment_m.norm() * 1e3),
                ("centring_mm", t.centring_m * 1e3),
                ("slip_mm", t.slip_m * 1e3),
            ] {
                rec.log(format!("{CLASP_SERIES}/{name}"), &rerun::Scalars::single(mm))?;
            }
            rec.disable_timeline("clasp");
            Ok(())
        });
    }

    /// The running calibration `run` judged after a clasp: the clasp points through the
    /// nominal models, and each method's estimate of B's base with its error.
    fn judged(&mut self, j: &Judgement) {
        let k = j.clasps as i64;
        let (estimate, errors) = (self.layout.estimate.clone(), self.layout.errors.clone());
        self.try_log(|rec| {
            rec.set_time_sequence("clasp", k);
            rec.log(
                NOMINAL_FK_A,
                &rerun::Points3D::new(j.nominal_points_world.iter().map(|p| v3(&p.0.coords))).with_radii([0.0025]),
            )?;
            rec.log(
                NOMINAL_FK_B,
                &rerun::Points3D::new(j.nominal_points_world.iter().map(|p| v3(&p.1.coords))).with_radii([0.0025]),
            )?;
            for (m, x, e) in &j.estimates {
                rec.log(format!("{estimate}/{}", m.name()), &transform(x))?;
                rec.log(format!("{estimate}/{}/axes", m.name()), &rerun::TransformAxes3D::new(0.15))?;
                rec.log(format!("{errors}/translation_mm/{}", m.name()), &rerun::Scalars::single(e.translation_mm))?;
                rec.log(format!("{errors}/rotation_deg/{}", m.name()), &rerun::Scalars::single(e.rotation_deg))?;
            }
            rec.disable_timeline("clasp");
            Ok(())
        });
    }

    fn failed(&mut self, failure: &ClaspFailure) {
        let text = format!("clasp {} failed ({}): {}", failure.clasp, failure.kind, failure.message);
        self.try_log(|rec| Ok(rec.log(LOG, &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::WARN))?));
    }

    fn retry(&mut self, clasp: &str, kind: FailureKind, message: &str) {
        let text = format!("clasp {clasp} is tried again after {kind}: {message}");
        self.try_log(|rec| Ok(rec.log(LOG, &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::WARN))?));
    }

    fn progress(&mut self, k: usize, n: usize) {
        let text = format!("clasp {}/{n} begins", k + 1);
        self.try_log(|rec| Ok(rec.log(LOG, &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO))?));
    }
}

impl Observer for Recorder {
    fn step(&mut self, cell: &Cell) {
        if self.every == 0 {
            self.start(cell);
        }
        if cell.steps().is_multiple_of(self.every) {
            self.log_cell(cell);
        }
    }

    fn event(&mut self, cell: &Cell, event: &Event) {
        match *event {
            Event::Planned { plans, nominal, prediction } => self.planned(cell, plans, nominal, prediction),
            Event::Started { k, n, .. } => self.progress(k, n),
            Event::Read(record) => self.clasp(cell, record),
            Event::Retry { clasp, kind, message } => self.retry(clasp, kind, message),
            Event::Failed(failure) => self.failed(failure),
            Event::Judged(j) => self.judged(j),
            Event::Phase { .. } => {}
        }
    }

    fn wants_judgement(&self) -> bool {
        true
    }
}

/// Where a recording goes.
#[derive(Debug, Clone)]
pub enum Sink {
    /// A `.rrd` file.
    File(std::path::PathBuf),
    /// A viewer spawned now (a person watching live).
    Spawn,
}

/// Opens a recording stream.
///
/// A file is written under a temporary name beside it; [`commit`] puts it in place once the
/// recording is whole, [`discard`] removes it (a failed run leaves no half recording).
pub fn open(sink: &Sink) -> Result<RecordingStream, OutputError> {
    let builder = rerun::RecordingStreamBuilder::new(APP_ID);
    match sink {
        Sink::File(p) => builder
            .save(crate::output::temporary_beside(p))
            .map_err(|e| OutputError::Recording { path: Some(p.clone()), message: format!("cannot record: {e}") }),
        Sink::Spawn => builder.spawn().map_err(|e| OutputError::Recording {
            path: None,
            message: format!("--spawn: cannot start a viewer: {e}"),
        }),
    }
}

/// Two observers at once (progress and recording).
pub struct Both<'a, A: Observer, B: Observer>(pub &'a mut A, pub &'a mut B);

impl<A: Observer, B: Observer> Observer for Both<'_, A, B> {
    fn step(&mut self, cell: &Cell) {
        self.0.step(cell);
        self.1.step(cell);
    }
    fn event(&mut self, cell: &Cell, event: &Event) {
        self.0.event(cell, event);
        self.1.event(cell, event);
    }
    fn wants_judgement(&self) -> bool {
        self.0.wants_judgement() || self.1.wants_judgement()
    }
}

/// Puts a finished file recording in place (nothing to do for a viewer).
pub fn commit(sink: &Sink) -> Result<(), OutputError> {
    match sink {
        Sink::File(p) => crate::output::commit(&crate::output::temporary_beside(p), p),
        Sink::Spawn => Ok(()),
    }
}

/// Removes an unfinished file recording.
pub fn discard(sink: &Sink) {
    if let Sink::File(p) = sink {
        let _ = std::fs::remove_file(crate::output::temporary_beside(p));
    }
}
