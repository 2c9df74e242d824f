//! The Rapier testbed: the default scene headless and across seeds, the physics trends of
//! the misalignment (medians over seeds), the Cramér–Rao explanation, determinism, bad scene
//! files and exit codes. Runs use 6 clasps (`clasps.count`): about 13 s of cell time each.

use std::path::Path;

use handclasp::calib::{Method, cramer_rao};
use handclasp::data::write_readings;
use handclasp::run::{RunResult, run_scene};
use handclasp::scene::load_scene;
use handclasp::sim::{Cell, Event, NoObserver, Observer};

use crate::cli_calibrate::{handclasp, scratch};

fn run(overrides: &[(&str, &str)]) -> RunResult {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let scene = load_scene(Path::new("scenes/default.toml"), &o).unwrap();
    run_scene(&scene, Method::Refined, &mut NoObserver).unwrap()
}

fn mean_misalignment_mm(r: &RunResult) -> f64 {
    let n = r.sim.records.len() as f64;
    r.sim.records.iter().map(|c| c.truth.misalignment_m.norm() * 1e3).sum::<f64>() / n
}

#[test]
fn default_scene_runs_headless_within_tolerance_and_calibrate_reproduces_it() {
    let dir = scratch("default-run");
    let out = handclasp(&["run", "scenes/default.toml", "--out", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("PASS"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(v["within_tolerance"], true);
    assert_eq!(v["clasps_used"], 12, "every default clasp succeeds");
    for k in ["truth", "error", "errors_by_method", "error_from_misalignment_only"] {
        assert!(v.get(k).is_some(), "result.json lacks {k}");
    }
    for m in ["gan-dai", "horn", "svd", "refined"] {
        assert!(v["errors_by_method"][m]["translation_mm"].as_f64().is_some(), "{m}");
    }
    // the misalignment comes from the physics: non-zero (micrometres with stiff contacts and a
    // force-driven grip), at most a few millimetres
    let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    let header: Vec<&str> = truth.lines().next().unwrap().split(',').collect();
    for col in ["clasp", "misalignment_mm", "centring_mm", "slip_mm", "grip_force_n", "settle_s"] {
        assert!(header.contains(&col), "truth.csv lacks {col}");
    }
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (centring, slip) = (col("centring_mm"), col("slip_mm"));
    for line in truth.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let m: f64 = f[1].parse().unwrap();
        assert!((0.001..5.0).contains(&m), "misalignment {m} mm out of range");
        // the contacts slide over the fingers while the grooves centre the ball: some slip at
        // every clasp, of the order of the centring (the contact points' path, which can
        // exceed the ball's net motion)
        let (c, s): (f64, f64) = (f[centring].parse().unwrap(), f[slip].parse().unwrap());
        assert!(s > 0.0 && s < 2.0 * c + 0.05, "{line}: slip {s} mm against centring {c} mm");
    }
    // the simulated readings go through the real-robot path and reproduce the estimate exactly
    let json = dir.join("again.json");
    let readings = dir.join("readings.csv");
    let out = handclasp(&[
        "calibrate",
        "--scene",
        "scenes/default.toml",
        "--readings",
        readings.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let again: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(again["base_a_from_base_b"]["matrix"], v["base_a_from_base_b"]["matrix"]);
}

#[test]
fn same_scene_and_seed_give_bit_identical_readings() {
    let a = run(&[("clasps.count", "6")]);
    let b = run(&[("clasps.count", "6")]);
    let text = |r: &RunResult| write_readings(&r.readings, &r.joints.0, &r.joints.1);
    assert_eq!(text(&a), text(&b));
    for (x, y) in a.readings.clasps.iter().zip(&b.readings.clasps) {
        for (p, q) in x.q_a.iter().chain(&x.q_b).zip(y.q_a.iter().chain(&y.q_b)) {
            assert_eq!(p.to_bits(), q.to_bits());
        }
    }
    // and another seed gives other readings
    let c = run(&[("clasps.count", "6"), ("seed", "7")]);
    assert_ne!(text(&a), text(&c));
}

/// The median misalignment (mm) over every clasp of `seeds` runs of 6 clasps, and the
/// number of failed clasps.
fn median_misalignment_over_seeds(seeds: &[u64], overrides: &[(&str, &str)]) -> (f64, usize) {
    let mut all = Vec::new();
    let mut failed = 0;
    for seed in seeds {
        let seed = seed.to_string();
        let mut o: Vec<(&str, &str)> = vec![("clasps.count", "6"), ("seed", &seed)];
        o.extend_from_slice(overrides);
        let r = run(&o);
        all.extend(r.sim.records.iter().map(|c| c.truth.misalignment_m.norm() * 1e3));
        failed += r.sim.failures.len();
    }
    all.sort_by(f64::total_cmp);
    (all[all.len() / 2], failed)
}

#[test]
fn the_clasp_captures_the_approach_error_and_centres_the_probe() {
    // The V-grooves pull the probe to the clasp centre wherever it first touches inside the
    // capture range, and the running estimate aims the later clasps: the misalignment left is
    // the clasp's own (about 0.01 mm), not the approach error's. Three seeds x 6 clasps each;
    // measured 0.012 mm (no error) and 0.012 mm (7 mm / 0.7 deg); 0.1 mm allows for the seed
    // spread of 18-clasp medians.
    let (none, f0) = median_misalignment_over_seeds(
        &[1, 2, 3],
        &[("approach.approach_error_mm", "0.0"), ("approach.approach_error_deg", "0.0")],
    );
    let (large, f1) = median_misalignment_over_seeds(
        &[1, 2, 3],
        &[("approach.approach_error_mm", "7.0"), ("approach.approach_error_deg", "0.7")],
    );
    eprintln!("median misalignment: no approach error {none:.3} mm; 7 mm / 0.7 deg {large:.3} mm");
    assert_eq!((f0, f1), (0, 0), "every clasp succeeds");
    assert!((large - none).abs() < 0.1, "misalignment {none:.3} -> {large:.3} mm");
    assert!(large < 0.6, "the probe is centred: {large:.3} mm");
}

#[test]
fn friction_resists_the_centring_more_as_the_grip_tightens() {
    // The fingers centre the probe against the friction of their own contacts: the friction
    // limit grows with the normal (grip) force, so a tighter grip leaves the probe further
    // from the clasp centre. Measured over three seeds: 4 N 0.010 mm, 16 N 0.020 mm.
    let (light, _) = median_misalignment_over_seeds(&[1, 2, 3], &[("controller.grip_force_n", "4.0")]);
    let (tight, _) = median_misalignment_over_seeds(&[1, 2, 3], &[("controller.grip_force_n", "16.0")]);
    eprintln!("median misalignment: grip 4 N {light:.3} mm; 16 N {tight:.3} mm");
    assert!(tight > 1.3 * light, "misalignment {light:.3} -> {tight:.3} mm");
}

#[test]
fn the_default_cell_calibrates_within_tolerance_at_every_seed() {
    // Not one lucky seed: five seeds of 6 clasps each, every clasp made, every calibration
    // within the scene's tolerance (2 mm / 0.2 deg). A 100-trial campaign of the full scene is
    // in the README.
    for seed in 1..=5u64 {
        let s = seed.to_string();
        let r = run(&[("clasps.count", "6"), ("seed", &s)]);
        eprintln!("seed {seed}: {:.3} mm / {:.4} deg", r.error.translation_mm, r.error.rotation_deg);
        assert!(r.sim.failures.is_empty(), "seed {seed}: {:?}", r.sim.failures);
        assert!(r.within_tolerance, "seed {seed}: {:.3} mm / {:.4} deg", r.error.translation_mm, r.error.rotation_deg);
    }
}

/// The misalignment at every step while B floats (mm), per clasp.
#[derive(Default)]
struct FloatWatch {
    current: Vec<f64>,
    traces: Vec<Vec<f64>>,
}

impl Observer for FloatWatch {
    fn step(&mut self, cell: &Cell) {
        if cell.b().floating() {
            let a = cell.a().tcp_world(cell.physics()).translation.vector;
            let b = cell.b().tcp_world(cell.physics()).translation.vector;
            self.current.push((a - b).norm() * 1e3);
        }
    }
    fn event(&mut self, _cell: &Cell, event: &Event) {
        if let Event::Read(_) = event {
            self.traces.push(std::mem::take(&mut self.current));
        }
    }
}

fn watched(overrides: &[(&str, &str)]) -> (RunResult, FloatWatch) {
    let mut o: Vec<(String, String)> = vec![("clasps.count".into(), "6".into())];
    o.extend(overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    let scene = load_scene(Path::new("scenes/default.toml"), &o).unwrap();
    let mut watch = FloatWatch::default();
    let r = run_scene(&scene, Method::Refined, &mut watch).unwrap();
    (r, watch)
}

#[test]
fn disturbances_steady_impulse_on_the_probe_and_a_shifting_probe() {
    let (free, free_watch) = watched(&[]);
    let (steady, _) = watched(&[("disturbance.force_n", "6.0")]);
    // 20 N for 50 ms on the gripper once the clasp has settled: it acts (the float is step
    // for step the unloaded one until it settles, then the misalignment departs from there) and
    // ends (the grooves pull the probe back: the settled misalignment is the unloaded one)
    let (impulse, watch) = watched(&[("disturbance.force_n", "20.0"), ("disturbance.duration_s", "0.05")]);
    // 6 N on A's probe goes into A's stiff arm (2e5 N m/rad), not into the floating clasp
    let (probe, _) = watched(&[("disturbance.force_n", "6.0"), ("disturbance.on", "\"probe\"")]);
    // the same 6 N on the gripper ramped up over 1 s once the clasp has settled: where it
    // ends, the clasp is where the steady load put it (within 10 um: the path differs)
    let (ramped, _) = watched(&[("disturbance.force_n", "6.0"), ("disturbance.ramp_s", "1.0")]);
    let (f, s) = (mean_misalignment_mm(&free), mean_misalignment_mm(&steady));
    let (i, p) = (mean_misalignment_mm(&impulse), mean_misalignment_mm(&probe));
    let ramp = mean_misalignment_mm(&ramped);
    assert!((ramp - s).abs() < 0.01, "ramped {ramp:.3} mm vs steady {s:.3} mm");
    let knocked: Vec<f64> = watch
        .traces
        .iter()
        .zip(&free_watch.traces)
        .map(|(a, b)| {
            a.get(b.len()..).unwrap_or_default().iter().map(|x| (x - b[b.len() - 1]).abs()).fold(0.0, f64::max)
        })
        .collect();
    let least = knocked.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!("no load {f:.3} mm, steady 6 N {s:.3}, knock {i:.3} (moved {knocked:.2?}), 6 N on the probe {p:.3}");
    // the steady 6 N (world -z) on the gripper is carried by the clasp and moves the probe in
    // it, against the fingers' synchronising stiffness along the closing axis: at most
    // F / (2 k_sync) = 6 / 80000 m = 0.075 mm there (the grooves hold the other two axes
    // through the stiff contacts); well below the clasp's capacity nothing slides away
    assert!((s - f).abs() > 0.01 && (s - f).abs() < 0.075, "steady load: {f:.3} -> {s:.3} mm");
    // back within 10 um of the unloaded misalignment (the steady load's effect is 43 um)
    assert!((i - f).abs() < 0.01, "after the knock: {i:.3} vs {f:.3} mm");
    assert!(least > 0.05, "every knock moved the probe in the fingers by over 0.05 mm: {knocked:.2?}");
    assert!((p - f).abs() < 0.01, "load on the probe: {p:.3} vs {f:.3} mm");
    // A shifts its probe 3 mm along world y while clasped and B follows it: the probe centre
    // where the readings are taken is 3 mm from the unshifted run's (A's servo error under
    // the clasp forces is micrometres; 0.3 mm is the tolerance), the misalignment stays small
    let (shifted, _) =
        watched(&[("disturbance.a_shift_mm", "3.0"), ("disturbance.direction_world", "[0.0, 1.0, 0.0]")]);
    let mut matched = 0;
    for r in &shifted.sim.records {
        let Some(base) = free.sim.records.iter().find(|b| b.id == r.id) else { continue };
        let d = (r.truth.probe_world - base.truth.probe_world) * 1e3;
        assert!((d - nalgebra::Vector3::new(0.0, 3.0, 0.0)).norm() < 0.3, "clasp {}: probe moved {d:?} mm", r.id);
        matched += 1;
    }
    assert!(matched >= 4, "{matched} clasps to compare");
    let m = mean_misalignment_mm(&shifted);
    assert!(m < 1.0, "B followed the probe: misalignment {m:.3} mm");
}

#[test]
fn without_model_errors_the_error_is_explained_by_the_misalignment() {
    // Kinematic errors, gearbox wind-up and encoder noise and quantisation off: only the
    // physical misalignment of the clasps is left. The optimal solvers' error must then be
    // within 3x the Cramér–Rao bound computed from the RMS true misalignment (as isotropic
    // residual noise) and the clasp geometry.
    let r = run(&[
        ("sensors.kinematic_errors", "false"),
        ("sensors.encoder_noise_counts", "0.0"),
        ("sensors.encoder_counts_per_rev", "0.0"),
        ("sensors.joint_stiffness_nm_per_rad", "0.0"),
    ]);
    let n = r.sim.records.len() as f64;
    let rms = (r.sim.records.iter().map(|c| c.truth.misalignment_m.norm_squared()).sum::<f64>() / n).sqrt();
    let sigma_r = rms / 3f64.sqrt();
    let pairs: Vec<_> = r
        .sim
        .records
        .iter()
        .map(|c| handclasp::calib::ClaspPair::new(c.id.clone(), c.truth.probe_in_base_a, c.truth.clasp_in_base_b))
        .collect();
    let crb = cramer_rao(&pairs, &r.truth, sigma_r);
    let crb_rot = (0..3).map(|k| crb[(k, k)]).sum::<f64>().sqrt().to_degrees();
    let crb_trans = (3..6).map(|k| crb[(k, k)]).sum::<f64>().sqrt() * 1e3;
    for (m, res) in &r.per_method {
        if *m == Method::GanDai {
            continue;
        }
        let (_, e) = res.as_ref().unwrap();
        eprintln!(
            "{m}: {:.4} mm / {:.5} deg; CRB {crb_trans:.4} mm / {crb_rot:.5} deg (RMS misalignment {:.3} mm)",
            e.translation_mm,
            e.rotation_deg,
            rms * 1e3
        );
        assert!(e.translation_mm < 3.0 * crb_trans, "{m}: {} mm vs CRB {crb_trans} mm", e.translation_mm);
        assert!(e.rotation_deg < 3.0 * crb_rot, "{m}: {} deg vs CRB {crb_rot} deg", e.rotation_deg);
    }
}

#[test]
fn every_scene_loads_and_its_clasps_are_planned() {
    let mut n = 0;
    for entry in std::fs::read_dir("scenes").unwrap() {
        let path = entry.unwrap().path();
        // hidden files are others' scratch copies (the docs' scripts write them)
        let hidden = path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with('.'));
        if path.extension().and_then(|e| e.to_str()) != Some("toml") || hidden {
            continue;
        }
        if handclasp::scene::cell::is_cell(&std::fs::read_to_string(&path).unwrap()) {
            // a cell of robots: `run` and `calibrate --cell` read it (tests/cells.rs), not load_scene
            let e = load_scene(&path, &[]).unwrap_err().to_string();
            assert!(e.contains("calibrate --cell"), "{e}");
            continue;
        }
        let scene = load_scene(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
        let cell = handclasp::sim::Cell::new(&handclasp::sim::SimSettings::of(&scene))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let plans = handclasp::plan::plan_all(&cell.a().nominal, &cell.b().nominal, &scene.plan_settings())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(plans.len() >= 4, "{}", path.display());
        n += 1;
    }
    assert!(n >= 3, "default, two-UR5e and slip scenes expected, found {n}");
}

#[test]
fn bad_scene_files_name_file_line_and_field() {
    let dir = scratch("bad-scenes");
    let good = std::fs::read_to_string("scenes/default.toml").unwrap().replace("\"../robots/", "\"robots/");
    // scene files resolve URDFs relative to themselves: write them next to a robots/ link
    let robots = dir.join("robots");
    if !robots.exists() {
        std::os::unix::fs::symlink(std::fs::canonicalize("robots").unwrap(), &robots).unwrap();
    }
    let line_of = |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let cases: Vec<(&str, String, String)> = vec![
        ("unknown", good.replace("dt_s = ", "dt_seconds = 1.0\ndt_s = "), format!(":{}:", line_of(&good, "dt_s = "))),
        (
            "type",
            good.replace("solver_iterations = 4", "solver_iterations = \"four\""),
            format!(":{}:", line_of(&good, "solver_iterations")),
        ),
        (
            "urdf",
            good.replace("robots/probe.urdf", "robots/nope.urdf"),
            format!(":{}: robots.a.tool: file", line_of(&good, "probe.urdf")),
        ),
        (
            "unreachable",
            good.replace(
                "count = 12\n",
                "targets_m = [[0.468, -0.042, 0.439], [0.456, -0.098, 0.278], [3.0, 0.0, 0.3], [0.472, 0.023, 0.352]]\n",
            )
            .replace("box_min_m = [0.45, -0.20, 0.25]\n", "")
            .replace("box_max_m = [0.75, 0.20, 0.50]\n", "")
            .replace("min_spread_m = 0.08\n", ""),
            "clasps.targets_m[2]: clasp 3: robot A".to_string(),
        ),
        (
            "value",
            good.replace("dt_s = 0.004166666666666667", "dt_s = -1.0"),
            format!(":{}: physics.dt_s: must be a positive", line_of(&good, "dt_s = ")),
        ),
        (
            "knock and ramp",
            good.replace("duration_s = 0.0", "duration_s = 0.05").replace("ramp_s = 0.0", "ramp_s = 2.0"),
            format!(":{}: disturbance.ramp_s: a load is a knock", line_of(&good, "ramp_s = 0.0")),
        ),
        (
            "pushed",
            good.replace("on = \"gripper\"", "on = \"elbow\""),
            format!(":{}: disturbance.on: unknown variant `elbow`, expected `gripper` or `probe`", line_of(&good, "on = \"gripper\"")),
        ),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        // the same error, at the same line, with an override of another key (the merged
        // scene is re-serialised: errors are placed in the text the user wrote) and in a
        // stress campaign of the file
        let out_dir = dir.join("out");
        let runs: [Vec<&str>; 3] = [
            vec!["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()],
            vec![
                "run",
                path.to_str().unwrap(),
                "--set",
                "physics.gravity_m_s2=[0.0, 0.0, -9.81]",
                "--out",
                out_dir.to_str().unwrap(),
            ],
            vec![
                "stress",
                path.to_str().unwrap(),
                "--trials",
                "1",
                "--set",
                "motion.retries=0",
                "--out",
                out_dir.to_str().unwrap(),
            ],
        ];
        for args in runs {
            if name == "unreachable" && args[0] == "stress" {
                // found while planning, so a campaign records it as the trial's error
                continue;
            }
            let out = handclasp(&args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{name} {args:?}: {stderr}");
            assert!(stderr.contains(&format!("{name}.toml")), "{name} {args:?}: no file name in {stderr}");
            assert!(stderr.contains(&needle), "{name} {args:?}: `{needle}` not in {stderr}");
        }
    }
    let out = handclasp(&["run", "scenes/none.toml"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_diverging_simulation_is_an_error_naming_the_clasp() {
    // A gravity of 1e9 m/s^2 blows the arms apart in the first step.
    let dir = scratch("diverge");
    let out = handclasp(&[
        "run",
        "scenes/default.toml",
        "--set",
        "physics.gravity_m_s2=[0.0, 0.0, -1e9]",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // exit code 3: the simulation failed (not bad input, not a missed tolerance)
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("error: clasp 1: diverged: the simulation diverged at t ="), "{stderr}");
    assert!(!stderr.contains("panicked"));
}

#[test]
fn too_few_surviving_clasps_exit_1_naming_each_failure() {
    // A settling timeout no clasp can meet: every clasp fails, the run is a simulation
    // outcome (exit 1), not bad input, and the message counts them and says why each failed.
    let dir = scratch("too-few");
    let out = handclasp(&[
        "run",
        "scenes/default.toml",
        "--set",
        "clasps.count=4",
        "--set",
        "motion.settle_timeout_s=0.05",
        "--set",
        "motion.retries=0",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("0 of 4 clasps survived"), "{stderr}");
    for k in 1..=4 {
        assert!(stderr.contains(&format!("clasp {k} failed (no settling)")), "clasp {k}: {stderr}");
    }
}

#[test]
fn a_held_clasp_does_not_slip_and_its_slip_reading_stays_put() {
    // The default clasp seated and held with no load (1 mN, for a direction): once the seating
    // is over, nothing moves in the fingers, and the slip reading, taken from the bodies'
    // poses, stays where it is. Integrating the solver's velocities instead read 35 um/s of
    // sliding here (20-35 um/s at every contact while no pose changed), 35 um over this
    // test's last second; the tolerance, 0.5 um over 1 s, is half the validate's 1 um/s.
    let scene = load_scene(Path::new("scenes/default.toml"), &[]).unwrap();
    let samples = handclasp::validate::clasp_under_load(
        &handclasp::validate::ValidateSettings::of(&scene),
        nalgebra::Vector3::x(),
        0.001,
        0.5,
        2.0,
    )
    .unwrap();
    let at = |t: f64| samples.iter().find(|s| s.t_s >= t).unwrap_or_else(|| panic!("no sample at {t} s"));
    let (a, b) = (at(1.5), samples.last().unwrap());
    assert!(b.t_s >= 2.4, "the hold ran {} s", b.t_s);
    let slid_um = (b.slid_m - a.slid_m) * 1e6;
    let moved_um =
        a.probe_on_fingers_m.iter().zip(&b.probe_on_fingers_m).map(|(p, q)| (q - p).norm()).fold(0.0, f64::max) * 1e6;
    assert!(slid_um < 0.5, "slip reading grew {slid_um:.3} um over {:.2} s", b.t_s - a.t_s);
    assert!(moved_um < 0.5, "the probe moved {moved_um:.3} um in the fingers");
}

#[test]
fn validate_compares_the_physics_with_mechanics() {
    // `handclasp validate` at the default scene's physics (about 13 s). What it finds today:
    // the block obeys Coulomb (onset within 10% of mu m g, hold drift under 1 um/s) and B's
    // Cartesian float deflects as 1/K_t along each gripper axis (10%); the contacts carry
    // the commanded grip force to 1% (5% allowed); the block pressed by a multibody finger
    // starts sliding 4.3% above mu (m g + 2 N) (10% allowed); one V-groove finger on a
    // carriage opens at 1.3% above Coulomb's wedge F (1 + mu) / (1 - mu). Robot A, pushed at
    // its TCP, gives way as its joint gains say, J (K + H)^-1 J^T, to 6% (10% allowed). The
    // clasp: along every signed axis the probe slips within 5% of the predicted capacity
    // (12.5 N across the grooves, 2F = 16 N along the closing axis) and at 80% of it does not
    // move in the fingers; a probe started 3 mm off centre comes to rest within 0.03 mm of it,
    // in the time the centring model (B's arm and the synchronised fingers) predicts (within
    // 8%). So every row passes and the command exits 0. These need friction in Rapier's biased pass
    // (`physics.stabilization_iterations = 0`: with its relaxation pass +z held 0.36 of the
    // capacity), contact recycling (`physics.contact_recycle_mm`: without it the held probe
    // crept 1.4-5.9 um/s) and joint servos that converge (`physics.pgs_iterations`, 5 or more,
    // 8 now, with `controller.arm_damping_nms_per_rad = 1500`: at 1 pass and 4000 N m s/rad A gave way
    // 5-13 times its gains and -y slipped at 0.80 of 2F).
    let dir = scratch("validate");
    let json = dir.join("validate.json");
    let out = handclasp(&["validate", "scenes/default.toml", "--json", json.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["scene"], "default");
    let experiments = v["experiments"].as_array().unwrap();
    let find = |name: &str, axis: Option<&str>| {
        experiments
            .iter()
            .find(|e| e["name"] == name && e["axis"].as_str() == axis)
            .unwrap_or_else(|| panic!("{name} {axis:?} missing: {stdout}"))
    };
    assert_eq!(experiments.len(), 27, "{stdout}");
    for (name, axis) in [
        ("block-slip-onset", None),
        ("finger-slip-onset", None),
        ("finger-wedge-onset", None),
        ("block-hold-drift", None),
        ("float-compliance", Some("x")),
        ("float-compliance", Some("y")),
        ("float-compliance", Some("z")),
        ("arm-stiffness", Some("x")),
        ("arm-stiffness", Some("y")),
        ("arm-stiffness", Some("z")),
        ("clasp-pull-out", Some("+x")),
        ("clasp-pull-out", Some("-x")),
        ("clasp-pull-out", Some("+y")),
        ("clasp-pull-out", Some("-y")),
        ("clasp-pull-out", Some("+z")),
        ("clasp-pull-out", Some("-z")),
        ("clasp-hold-drift", Some("+x")),
        ("clasp-hold-drift", Some("-x")),
        ("clasp-hold-drift", Some("+y")),
        ("clasp-hold-drift", Some("-y")),
        ("clasp-hold-drift", Some("+z")),
        ("clasp-hold-drift", Some("-z")),
        ("clasp-centring", Some("x")),
        ("clasp-centring", Some("z")),
        ("clasp-centring-time", Some("x")),
        ("clasp-centring-time", Some("z")),
    ] {
        assert_eq!(find(name, axis)["pass"], true, "{name} {axis:?}: {stdout}");
    }
    let grip = find("grip-force", None);
    assert_eq!(grip["pass"], true, "{stdout}");
    assert_eq!(grip["predicted"].as_f64(), Some(8.0));
    for e in experiments {
        assert!(e["measured"].as_f64().is_some_and(f64::is_finite), "{e}");
    }
    // every row passes, and the exit code says so
    assert!(experiments.iter().all(|e| e["pass"] == true), "{stdout}");
    assert_eq!(out.status.code(), Some(0), "{stdout}");
}

#[test]
fn validate_fails_with_exit_1_where_the_arm_servos_do_not_converge() {
    // At Rapier's one Gauss-Seidel pass per substep and joint damping of 4000 N m s/rad, the
    // arms' joint servos do not converge (no warm start for a multibody's motors): robot A,
    // pushed with 10 N at its TCP, gives way 5-13 times what its gains say. The arm-stiffness
    // rows fail on that, by far more than their 10%, and the command exits 1.
    let dir = scratch("validate-soft-arm");
    let json = dir.join("validate.json");
    let out = handclasp(&[
        "validate",
        "scenes/default.toml",
        "--set",
        "physics.pgs_iterations=1",
        "--set",
        "controller.arm_damping_nms_per_rad=4000.0",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let arm: Vec<&serde_json::Value> =
        v["experiments"].as_array().unwrap().iter().filter(|e| e["name"] == "arm-stiffness").collect();
    assert_eq!(arm.len(), 3, "{stdout}");
    for e in arm {
        let ratio = e["measured"].as_f64().unwrap() / e["predicted"].as_f64().unwrap();
        assert!(e["pass"] == false && ratio > 3.0, "{e}: {stdout}");
    }
}

/// `handclasp validate` on the default scene with these `--set` values, as a user runs it: its
/// exit code, the rows of its JSON and its stdout.
fn validate_with(name: &str, sets: &[&str]) -> (Option<i32>, Vec<serde_json::Value>, String) {
    let json = scratch(name).join("validate.json");
    let mut args = vec!["validate", "scenes/default.toml", "--json", json.to_str().unwrap()];
    for set in sets {
        args.extend(["--set", set]);
    }
    let out = handclasp(&args);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = v["experiments"].as_array().unwrap().clone();
    (out.status.code(), rows, String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The failing rows of a validate JSON, as `name axis`.
fn failing(rows: &[serde_json::Value]) -> Vec<String> {
    rows.iter()
        .filter(|e| e["pass"] == false)
        .map(|e| format!("{} {}", e["name"].as_str().unwrap(), e["axis"].as_str().unwrap_or("-")))
        .collect()
}

#[test]
fn at_finger_friction_1_validate_passes_with_the_default_projection_and_fails_with_rapiers() {
    // At finger friction 1.0 Rapier's own friction projection fails the centring times: the
    // probe centres 27-32% faster than the groove's drive allows, its friction turned partly
    // across the slip. With both friction rows of a sliding contact stepped by one step size
    // (vendor/rapier3d/PATCH.md; the default, "coulomb") every row passes, with the same
    // tolerances.
    let (code, rows, stdout) = validate_with("validate-coulomb", &["physics.finger_friction=1.0"]);
    assert_eq!((code, failing(&rows).len()), (Some(0), 0), "{stdout}");
    let rapier = ["physics.finger_friction=1.0", "physics.friction_projection=\"rapier\""];
    let (code, rows, stdout) = validate_with("validate-rapier", &rapier);
    assert_eq!(code, Some(1), "{stdout}");
    assert_eq!(failing(&rows), ["clasp-centring-time x", "clasp-centring-time z"], "{stdout}");
}

#[test]
fn at_finger_friction_1_and_a_4_n_grip_validate_passes_seated_from_an_exact_aim() {
    // mu 0.3 with a 4 N grip, where the groove's drive barely beats the friction. Seated through
    // the scene's rough base guess (about 8 mm of centring) the ball rested 0.22 mm off centre on
    // one wall of the crossing groove with the other finger's friction at its limit, and a +z
    // load released it at 0.59 of the capacity (+z 5.41 N, -z 6.96 N against 9.13, at 5
    // Gauss-Seidel passes). The load rows now seat from an exact aim (the friction the closing
    // leaves, not a long centring's); the centring rows time a 4.9 s centring (the model:
    // 4.4 s) instead of stopping at the scene's 3 s settling time.
    let (code, rows, stdout) =
        validate_with("validate-corner", &["physics.finger_friction=1.0", "controller.grip_force_n=4.0"]);
    assert_eq!(code, Some(0), "{stdout}");
    assert_eq!(rows.len(), 27, "{stdout}");
    assert!(rows.iter().all(|e| e["pass"] == true && e["measured"].as_f64().is_some_and(f64::is_finite)), "{stdout}");
}

#[test]
fn at_finger_friction_1_and_a_16_n_grip_the_clasp_needs_8_gauss_seidel_passes() {
    // mu 0.3 with a 16 N grip, the hardest clasp of the box. At 5 passes its contact rows did
    // not converge: along x it gave way from 0.7 of its capacity and left its elastic line at
    // 0.82 (+x) and 0.85 (-x) before it slid off at about 0.95. At 8 (the default) +x and -x
    // pull out at 1.00 and 0.98 and every row passes. (With the mass matrix formed once per
    // step, session 19, 5 passes pull out at 0.90 of the capacity along +x, just inside the
    // 10% tolerance, and at 0.86 along -x, which fails: 33.00 and 31.29 N against 36.50.)
    let hard = ["physics.finger_friction=1.0", "controller.grip_force_n=16.0"];
    let (code, rows, stdout) = validate_with("validate-16n", &hard);
    assert_eq!((code, failing(&rows).len()), (Some(0), 0), "{stdout}");
    let (code, rows, stdout) = validate_with("validate-16n-5", &[hard[0], hard[1], "physics.pgs_iterations=5"]);
    assert_eq!(code, Some(1), "{stdout}");
    assert_eq!(failing(&rows), ["clasp-pull-out -x"], "{stdout}");
}

#[test]
fn a_clasp_that_times_out_while_centring_teaches_the_next_aim() {
    // The slip scene at finger friction 0.8 (mu 0.24, 4 N grip), unloaded, at a seed whose
    // rough base guess puts the probe 7 mm off along the tool: the groove's drive barely beats
    // the friction and the float's spring there, and the first clasp is still centring at the
    // 3 s timeout. Before any clasp is read there is no running estimate, so every clasp used
    // to be aimed through the same guess and failed alike: 1 of 8 survived and the run could
    // not calibrate. Now the retry and the clasps after it aim where the float had moved B (its
    // encoders through the nominal model): 7 of 8 survive, and the run passes.
    let dir = scratch("reaim");
    let out = handclasp(&[
        "run",
        "scenes/slip_stress.toml",
        "--seed",
        "2066450230860604003",
        "--set",
        "disturbance.capacity_fraction=0.0",
        "--set",
        "physics.finger_friction=0.8",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("7 clasps, 1 failed"), "{stdout}");
    assert!(stdout.contains("clasp 1 FAILED (no settling)"), "{stdout}");
}

#[test]
fn a_clasp_stopped_up_a_grooves_wall_is_not_read() {
    // The slip scene at finger friction 1.0 (mu 0.3, 4 N grip), unloaded and rejecting unseated
    // clasps as every other scene does (its campaign reads them on purpose), at a seed whose
    // first clasp meets the probe 8.3 mm off along the tool: the groove's drive no longer beats
    // the friction and the float's spring, and the ball stops 6 mm up a wall, at rest. It used
    // to be read as a clasp (6.7 mm misaligned), the running estimate learned it, and the 7
    // clasps after it met the probe 6-7.5 mm off and none settled: 1 of 8 survived. The fingers
    // show it (3 mm short of their seated stroke), so it is not read: it is tried again, the
    // later clasps aim where its float moved B, and 6 of 8 survive, none of them read off its
    // seat (misalignment under 0.1 mm at every clasp read). The retry of clasp 1 and clasp 2
    // are still centring at the 3 s timeout (B's TCP moving 25-28 um per 0.1 s): the full
    // friction of the Coulomb projection (the default) slows the centring at mu 1.0 and 4 N;
    // with `physics.friction_projection = "rapier"` 7 of 8 survive.
    let dir = scratch("not-seated");
    let out = handclasp(&[
        "run",
        "scenes/slip_stress.toml",
        "--seed",
        "4403985962195772100",
        "--set",
        "disturbance.capacity_fraction=0.0",
        "--set",
        "physics.finger_friction=1.0",
        "--set",
        "motion.reject_unseated=true",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("6 clasps, 2 failed"), "{stdout}");
    assert!(stderr.contains("clasp 1: not seated: the fingers stand"), "{stderr}");
    let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    let worst = truth.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap()).fold(0.0, f64::max);
    assert!(worst < 0.1, "a clasp was read {worst} mm off its seat");
}

#[test]
fn a_gripper_without_fingers_is_bad_input_not_a_panic() {
    // B holding the probe instead of a gripper: nothing can clasp. Refused when the cell is
    // built (exit 2, naming the robot and the tool), not a panic on the first finger.
    let dir = scratch("no-fingers");
    let text = std::fs::read_to_string("scenes/default.toml").unwrap().replace("\"../robots/", "\"robots/");
    let robots = dir.join("robots");
    if !robots.exists() {
        std::os::unix::fs::symlink(std::fs::canonicalize("robots").unwrap(), &robots).unwrap();
    }
    let path = dir.join("no_fingers.toml");
    std::fs::write(&path, text.replace("tool = \"robots/gripper.urdf\"", "tool = \"robots/probe.urdf\"")).unwrap();
    let out = handclasp(&["run", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("robot B: the tool") && stderr.contains("no prismatic finger joint"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn identification_in_the_identify_scene_lowers_the_coordination_error() {
    // scenes/identify.toml: the default cell with 30 clasps, joint offsets, link lengths and
    // joint compliances identified. On held-out clasp-like poses (never calibrated on) both
    // robots are sent to the same point through each model; the true TCPs' distance is the
    // coordination error. Measured at seeds 1-3: identified 0.015 / 0.014 / 0.012 mm,
    // base-only 0.193 / 0.169 / 0.200 mm. The identified model must stay under 0.15 mm and be
    // at least 3 times better at every seed.
    for seed in 1..=3u64 {
        let s = seed.to_string();
        let scene = load_scene(Path::new("scenes/identify.toml"), &[("seed".to_string(), s)]).unwrap();
        let r = run_scene(&scene, Method::Refined, &mut NoObserver).unwrap();
        assert!(r.sim.failures.is_empty(), "seed {seed}: {:?}", r.sim.failures);
        let by = |m: &str| r.coordination.iter().find(|(k, _)| k.name() == m).map(|(_, c)| *c).unwrap();
        let (base, id) = (by("base-only"), by("identified"));
        eprintln!("seed {seed}: coordination base-only {:.3} mm, identified {:.3} mm", base.rms_mm, id.rms_mm);
        assert!(id.points >= 30, "seed {seed}: {} held-out poses reached", id.points);
        assert!(id.rms_mm <= 0.15, "seed {seed}: identified coordination {:.3} mm", id.rms_mm);
        assert!(base.rms_mm >= 3.0 * id.rms_mm, "seed {seed}: {:.3} vs {:.3} mm", base.rms_mm, id.rms_mm);
        let held: Vec<&str> = r.identification.unidentifiable.iter().map(|u| u.parameter.as_str()).collect();
        assert!(held.contains(&"a.shoulder_pan_joint.zero_offset"), "{held:?}");
    }
}

#[test]
fn designed_clasps_run_in_the_cell_and_report_their_prediction() {
    // d-optimal clasps from 400 candidates, 6 of them, at three seeds: every one is made
    // (reachable, no collision, settles), the calibration is within tolerance, and the
    // design model's prediction for the clasps made is reported (the prior's kinematic part
    // is most of it: the scene states a prior)
    for seed in ["1", "2", "3"] {
        let r = run(&[
            ("clasps.count", "6"),
            ("clasps.plan", "\"d-optimal\""),
            ("clasps.plan_candidates", "400"),
            ("seed", seed),
        ]);
        assert!(r.sim.failures.is_empty(), "seed {seed}: {:?}", r.sim.failures);
        assert!(r.within_tolerance, "seed {seed}: {:.3} mm", r.error.translation_mm);
        let p = r.predicted.expect("6 clasps determine the base");
        let (clasp, total) = (p.clasp_1sigma().translation_rss_mm, p.total_1sigma().translation_rss_mm);
        assert!(clasp > 0.0 && total > 2.0 * clasp, "seed {seed}: clasp {clasp} mm, with the prior {total} mm");
    }
}

#[test]
fn every_clasp_goes_through_the_phases_in_order() {
    // the sequence as its observer sees it: each clasp started, its phases in the order of
    // Phase::SEQUENCE, read once, and judged by the run after its readings
    #[derive(Default)]
    struct Phases {
        seen: Vec<(String, handclasp::sim::Phase)>,
        read: Vec<String>,
        judged: Vec<usize>,
    }
    impl Observer for Phases {
        fn event(&mut self, _cell: &Cell, event: &Event) {
            match event {
                Event::Phase { clasp, phase } => self.seen.push((clasp.to_string(), *phase)),
                Event::Read(r) => self.read.push(r.id.clone()),
                Event::Judged(j) => self.judged.push(j.clasps),
                _ => {}
            }
        }
        fn wants_judgement(&self) -> bool {
            true
        }
    }
    let o = vec![("clasps.count".to_string(), "4".to_string()), ("seed".to_string(), "2".to_string())];
    let scene = load_scene(Path::new("scenes/default.toml"), &o).unwrap();
    let mut p = Phases::default();
    let r = run_scene(&scene, Method::Refined, &mut p).unwrap();
    assert!(r.sim.failures.is_empty(), "{:?}", r.sim.failures);
    let ids: Vec<String> = r.sim.records.iter().map(|c| c.id.clone()).collect();
    assert_eq!(p.read, ids);
    assert_eq!(p.judged, [1, 2, 3, 4]);
    for id in &ids {
        let phases: Vec<handclasp::sim::Phase> = p.seen.iter().filter(|(c, _)| c == id).map(|(_, ph)| *ph).collect();
        assert_eq!(phases, handclasp::sim::Phase::SEQUENCE, "clasp {id}");
    }
}
