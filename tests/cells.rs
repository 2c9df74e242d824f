//! `scenes/three_robots.toml` end to end without physics: `cell-readings` (inverse kinematics on
//! the true chains) and `calibrate --cell`, the acceptance figures of the cells issue over 30
//! seeds measured from the same readings, and the refusals naming file, line and pair.
//!
//! The readings come from IK, not from the testbed (which does not run cells yet): each
//! clasp's misalignment is an isotropic 10 um (the default cell's clasp scatter is 3-11 um per
//! axis) and the encoders carry half a count of noise; contact mechanics are not modelled.

use std::path::Path;

use handclasp::calib::{CellOptions, KinematicPrior, calibrate_cell};
use handclasp::cell::{SyntheticNoise, problem, synthetic, true_bases};
use handclasp::scene::cell::load_cell;
use nalgebra::{Isometry3, Vector3};

use crate::cli_calibrate::{handclasp, scratch};

const CELL: &str = "scenes/three_robots.toml";

/// A copy of a shipped scene's text written into a scratch folder (not `scenes/`, which other
/// tests read as they run), its `../robots/` paths made absolute.
fn scratch_scene(tag: &str, text: &str) -> std::path::PathBuf {
    let robots = std::env::current_dir().unwrap().join("robots");
    let text = text.replace("\"../robots/", &format!("\"{}/", robots.display()));
    let path = scratch(tag).join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn translation_error(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> f64 {
    (est.inverse() * truth).translation.vector.norm()
}

#[test]
fn the_three_robot_cell_meets_the_joint_and_false_alarm_figures_over_30_seeds() {
    let cell = load_cell(Path::new(CELL)).unwrap();
    let truth = true_bases(&cell).unwrap();
    let noise = SyntheticNoise { kinematic_errors: false, ..Default::default() };
    let (mut joint, mut direct, mut chained) = (0.0, 0.0, 0.0);
    let (mut loop_alarms, mut any_alarms) = (0, 0);
    for seed in 1..=30 {
        let readings = synthetic(&cell, seed, &noise).unwrap();
        let cal = calibrate_cell(&problem(&cell, &readings, None).unwrap(), &CellOptions::default()).unwrap();
        for r in (0..3).filter(|&r| r != cell.reference) {
            joint += translation_error(&cal.bases[r].reference_from_base, &truth[r]).powi(2);
            direct += translation_error(&cal.direct[r].unwrap(), &truth[r]).powi(2);
            chained += translation_error(&cal.chained[r].unwrap(), &truth[r]).powi(2);
        }
        loop_alarms += cal.loops.iter().any(|l| !l.consistent) as usize;
        any_alarms += (!cal.consistent()) as usize;
    }
    let (rd, rc) = ((joint / direct).sqrt(), (joint / chained).sqrt());
    eprintln!(
        "three_robots, 30 seeds: joint rms {:.4} mm, direct {:.4} mm, chained {:.4} mm: ratios {rd:.3} / {rc:.3}; \
         false alarms: loop {loop_alarms}/30, any check {any_alarms}/30",
        (joint / 60.0).sqrt() * 1e3,
        (direct / 60.0).sqrt() * 1e3,
        (chained / 60.0).sqrt() * 1e3
    );
    assert!(rd <= 0.9, "joint / direct {rd}");
    assert!(rc <= 0.65, "joint / chained {rc}");
    // at loop_alpha = 0.01, at most 5% of 30 seeds (one)
    assert!(loop_alarms <= 1, "loop false alarms {loop_alarms} of 30");
}

#[test]
fn a_2_mm_probe_tcp_error_fails_the_loop_and_names_the_pair_over_30_seeds() {
    let mut cell = load_cell(Path::new(CELL)).unwrap();
    let kr6 = cell.index("kr6").unwrap();
    let faulty = cell.pairs.iter().position(|p| p.probe == kr6).unwrap();
    let noise = SyntheticNoise { kinematic_errors: false, ..Default::default() };
    let (mut failed, mut named) = (0, 0);
    for seed in 1..=30u64 {
        // 2 mm along each TCP axis in turn
        cell.robots[kr6].probe_tcp_error_m = Vector3::ith((seed % 3) as usize, 2e-3);
        let readings = synthetic(&cell, seed, &noise).unwrap();
        let cal = calibrate_cell(&problem(&cell, &readings, None).unwrap(), &CellOptions::default()).unwrap();
        failed += cal.loops.iter().any(|l| !l.consistent) as usize;
        named += (cal.suspect_edge == Some(faulty)) as usize;
    }
    eprintln!("2 mm TCP error on kr6's probe, 30 seeds: loop fails {failed}, ur5e_c/kr6 named {named}");
    assert!(failed >= 29, "the loop failed in {failed} of 30 (95% asked)");
    assert!(named >= 27, "the faulty pair was named in {named} of 30 (90% asked)");
}

#[test]
fn with_kinematic_errors_and_the_stated_prior_the_checks_hold_and_still_catch_a_wrong_tcp() {
    // The cell's stated kinematic errors on, its [calibration] prior (0.015 deg, 0.12 mm) in
    // the covariances: no false alarm should come from the kinematic errors themselves.
    let mut cell = load_cell(Path::new(CELL)).unwrap();
    let (offset, link) = cell.prior.expect("three_robots.toml states a prior");
    let prior =
        KinematicPrior { zero_offset_sigma_rad: offset, link_length_sigma_m: link, compliance_sigma_rad_per_nm: None };
    let kr6 = cell.index("kr6").unwrap();
    let faulty = cell.pairs.iter().position(|p| p.probe == kr6).unwrap();
    let noise = SyntheticNoise::default();
    let (mut alarms, mut failed, mut named) = (0, 0, 0);
    for seed in 1..=30u64 {
        cell.robots[kr6].probe_tcp_error_m = Vector3::zeros();
        let readings = synthetic(&cell, seed, &noise).unwrap();
        let cal = calibrate_cell(&problem(&cell, &readings, Some(&prior)).unwrap(), &CellOptions::default()).unwrap();
        alarms += cal.loops.iter().any(|l| !l.consistent) as usize;
        cell.robots[kr6].probe_tcp_error_m = Vector3::ith((seed % 3) as usize, 2e-3);
        let readings = synthetic(&cell, seed, &noise).unwrap();
        let cal = calibrate_cell(&problem(&cell, &readings, Some(&prior)).unwrap(), &CellOptions::default()).unwrap();
        failed += cal.loops.iter().any(|l| !l.consistent) as usize;
        named += (cal.suspect_edge == Some(faulty)) as usize;
    }
    eprintln!(
        "kinematic errors on, prior stated, 30 seeds: loop false alarms {alarms}; 2 mm TCP error: loop fails {failed}, named {named}"
    );
    assert!(alarms <= 1, "loop false alarms {alarms} of 30");
    assert!(failed >= 29, "the loop failed in {failed} of 30");
    assert!(named >= 27, "named in {named} of 30");
}

#[test]
fn a_cell_calibrates_from_the_command_line_and_a_bad_pair_exits_1_naming_it() {
    let dir = scratch("cell");
    let readings = dir.join("readings.csv");
    let json = dir.join("cell.json");
    // Kinematic errors off: with them the pairs disagree by more than their noise says (the
    // loop check then fails; docs/cells.md), since the pairwise covariances hold no kinematic prior.
    let out = handclasp(&[
        "cell-readings",
        CELL,
        "--seed",
        "3",
        "--no-kinematic-errors",
        "--out",
        readings.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = handclasp(&[
        "calibrate",
        "--cell",
        CELL,
        "--readings",
        readings.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("ur5e > ") && stdout.contains("no pair is suspect"), "{stdout}");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["reference"], "ur5e");
    assert_eq!(doc["bases"].as_object().unwrap().len(), 3);
    assert_eq!(doc["loops"].as_array().unwrap().len(), 1);
    assert_eq!(doc["edges"].as_array().unwrap().len(), 3);
    assert!(doc["suspect_edge"].is_null());
    assert_eq!(doc["joint_covariance"].as_array().unwrap().len(), 12);
    assert!(
        doc["pairwise"]["ur5e_c/kr6"]["base_a_from_base_b"].is_object() || doc["pairwise"]["ur5e_c/kr6"].is_object()
    );

    // the same cell with a wrongly taught probe TCP on kr6
    let text = std::fs::read_to_string(CELL)
        .unwrap()
        .replace("probe_tcp_error_mm = [0.0, 0.0, 0.0]", "probe_tcp_error_mm = [0.0, 2.0, 0.0]");
    let faulty = scratch_scene("faulty", &text);
    let bad = dir.join("bad.csv");
    let out = handclasp(&[
        "cell-readings",
        faulty.to_str().unwrap(),
        "--seed",
        "3",
        "--no-kinematic-errors",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = handclasp(&["calibrate", "--cell", CELL, "--readings", bad.to_str().unwrap()]);
    std::fs::remove_file(&faulty).unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("INCONSISTENT") && stdout.contains("suspect: ur5e_c grips kr6 (leaving it out"),
        "{stdout}"
    );
}

#[test]
fn cell_input_errors_name_the_file_line_and_pair() {
    let dir = scratch("cell-bad");
    // a row naming a pair the cell does not have
    let readings = dir.join("readings.csv");
    let out = handclasp(&["cell-readings", CELL, "--seed", "1", "--out", readings.to_str().unwrap()]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(&readings).unwrap();
    let swapped = text.replacen("\nkr6-ur5e-03,kr6/ur5e,", "\nkr6-ur5e-03,ur5e/kr6,", 1);
    let bad = dir.join("swapped.csv");
    std::fs::write(&bad, swapped).unwrap();
    let out = handclasp(&["calibrate", "--cell", CELL, "--readings", bad.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(":5") && stderr.contains("`ur5e/kr6` is not a pair of the cell"), "{stderr}");

    // a pair naming a robot the cell does not have: file and line of the key
    let cell_text = std::fs::read_to_string(CELL).unwrap().replacen(
        "gripper = \"ur5e_c\"\nprobe = \"kr6\"",
        "gripper = \"ur5e_c\"\nprobe = \"kr7\"",
        1,
    );
    let bad_cell = scratch_scene("badcell", &cell_text);
    let out = handclasp(&["calibrate", "--cell", bad_cell.to_str().unwrap(), "--readings", readings.to_str().unwrap()]);
    std::fs::remove_file(&bad_cell).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = cell_text.lines().position(|l| l == "probe = \"kr7\"").unwrap() + 1;
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!(":{line}")) && stderr.contains("no robot `kr7`"), "{stderr}");

    // what is not built for cells says so (exit 2), naming what reads a cell
    let out = handclasp(&["run", CELL, "--bag", dir.join("b.mcap").to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--bag is not built for cells yet"), "{stderr}");
    let out = handclasp(&["validate", CELL]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("handclasp run FILE") && stderr.contains("calibrate --cell"), "{stderr}");
}

/// A copy of the shipped cell with 4 clasps a pair (the shipped 12 take three times as long).
fn short_cell(tag: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(CELL).unwrap().replace("count = 12", "count = 4");
    scratch_scene(tag, &text)
}

#[test]
fn the_testbed_runs_a_cell_and_judges_every_base_against_the_truth() {
    let dir = scratch("cell-run");
    let cell = short_cell("cellrun");
    let out = handclasp(&["run", cell.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    std::fs::remove_file(&cell).unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("PASS: joint solution kr6 ") && stdout.contains("pair ur5e_c/kr6: 4 clasps"), "{stdout}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    for solution in ["joint", "direct", "chained"] {
        for robot in ["kr6", "ur5e_c"] {
            let e = doc["errors_by_solution"][solution][robot]["translation_mm"].as_f64().unwrap();
            // the tolerance: the testbed's pairs err by 0.3-0.9 mm with the scene's kinematic errors
            assert!(e > 0.0 && e < 2.0, "{solution} {robot}: {e} mm");
        }
    }
    assert!(doc["errors_by_solution"]["joint"]["ur5e"].is_null(), "the reference has no error");
    assert_eq!(doc["loops"].as_array().unwrap().len(), 1);
    assert_eq!(doc["loops"][0]["robots"].as_array().unwrap().len(), 3);
    assert_eq!(doc["edges"].as_array().unwrap().len(), 3);
    assert!(doc["suspect_edge"].is_null() && doc["consistent"] == true, "{doc}");
    let pairs = doc["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 3);
    for p in pairs {
        assert_eq!(p["clasps"], 4, "{p}");
        assert!(p["coordination_error_mm"]["base-only"].as_f64().unwrap() > 0.0, "{p}");
    }
    let readings = std::fs::read_to_string(dir.join("readings.csv")).unwrap();
    assert!(readings.starts_with("clasp,pair,ur5e.shoulder_pan_joint,"), "{readings}");
    assert_eq!(readings.lines().count(), 13);
    assert_eq!(readings.lines().filter(|l| l.contains(",ur5e_c/kr6,")).count(), 4);
    let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    assert!(truth.starts_with("pair,clasp,") && truth.lines().count() == 13, "{truth}");
    // the run's readings calibrate as a real cell's would, to the same joint solution
    let again = handclasp(&["calibrate", "--cell", CELL, "--readings", dir.join("readings.csv").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&again.stdout);
    let kr6 = doc["bases"]["kr6"]["reference_from_base"]["translation_m"][0].as_f64().unwrap();
    assert!(text.contains(&format!("{:.3}", kr6 * 1e3)), "{text}");
}

#[test]
fn a_robot_standing_in_the_way_fails_the_clasps_naming_it() {
    let dir = scratch("bystander");
    let text = std::fs::read_to_string("scenes/default.toml").unwrap().replace("count = 12", "count = 4")
        + r#"
[bystanders.obstacle]
arm = "../robots/ur5e.urdf"
tool = "../robots/probe.urdf"
world_from_base = { xyz_m = [0.6, 0.0, -0.6], rpy_deg = [0.0, 0.0, 0.0] }
home_rad = [0.0, -1.5707963, 0.0, -1.5707963, 0.0, 0.0]
"#;
    // a UR5e standing upright under the clasp box, its wrist in the box
    let path = scratch_scene("bystander-scene", &text);
    let out = handclasp(&["run", path.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    std::fs::remove_file(&path).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("touches the standing robot `obstacle`"), "{stderr}");
}

#[test]
fn a_cell_run_replays_its_seed_and_records_every_robot() {
    let cell = short_cell("cellseed");
    let c = cell.to_str().unwrap();
    let (d1, d2, d3) = (scratch("cell-seed-1"), scratch("cell-seed-2"), scratch("cell-seed-3"));
    let rrd = d1.join("cell.rrd");
    let run = |dir: &Path, extra: &[&str]| {
        let mut args = vec!["run", c, "--out", dir.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = handclasp(&args);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::read_to_string(dir.join("readings.csv")).unwrap()
    };
    // a recording hears the pairs in turn; without one they run at once: the same readings
    let first = run(&d1, &["--seed", "7", "--rrd", rrd.to_str().unwrap()]);
    let again = run(&d2, &["--seed", "7", "--set", "tolerance.translation_mm=3.0"]);
    let other = run(&d2, &["--seed", "8"]);
    let parallel = run(&d3, &["--seed", "7", "--jobs", "3"]);
    assert_eq!(first, parallel, "the pairs at once give the same readings as in turn");
    std::fs::remove_file(&cell).unwrap();
    assert_eq!(first, again, "the same seed gives the same readings (a recording and a tolerance change nothing)");
    assert_ne!(first, other, "another seed, other readings");
    // the recording is whole (written under a temporary name and put in place): a Rerun file
    let bytes = std::fs::read(&rrd).unwrap();
    assert!(bytes.len() > 100_000 && bytes.starts_with(b"RRF2"), "{} bytes", bytes.len());
    let names = ["world/ur5e/", "world/kr6/", "world/ur5e_c/", "world/cell/graph/", "world/cell/loops/"];
    for n in names {
        assert!(bytes.windows(n.len()).any(|w| w == n.as_bytes()), "the recording names {n}");
    }
    let out = handclasp(&["run", "scenes/default.toml", "--jobs", "2", "--out", d3.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "--jobs is a cell's");
    // a key the cell does not have is bad input naming it
    let out = handclasp(&["run", CELL, "--set", "physics.no_such_key=1", "--out", d3.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("physics.no_such_key") && stderr.contains("three_robots.toml:"), "{stderr}");
}

#[test]
fn a_cell_campaign_has_per_base_and_loop_columns_and_resumes() {
    let cell = short_cell("cellstress");
    let dir = scratch("cell-stress");
    let args = ["stress", cell.to_str().unwrap(), "--trials", "2", "--jobs", "2", "--out", dir.to_str().unwrap()];
    let out = handclasp(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let trials = std::fs::read_to_string(dir.join("trials.jsonl")).unwrap();
    assert_eq!(trials.lines().count(), 2);
    for line in trials.lines() {
        let t: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(t["clasps"], 12, "{t}");
        for robot in ["kr6", "ur5e_c"] {
            for s in ["joint", "direct", "chained"] {
                assert!(t["cell"]["bases"][robot][s]["translation_mm"].as_f64().unwrap() > 0.0, "{t}");
            }
        }
        assert_eq!(t["cell"]["loops"][0]["robots"].as_array().unwrap().len(), 3, "{t}");
        assert_eq!(t["cell"]["pairs"].as_array().unwrap().len(), 3, "{t}");
    }
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    for needle in ["| kr6 | joint |", "| ur5e_c | chained |", "| ur5e-ur5e_c-kr6 | ", "| ur5e_c/kr6 | ", "joint/direct"]
    {
        assert!(md.contains(needle), "{needle}: {md}");
    }
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 3, "{csv}");
    assert!(dir.join("error_cdf.png").is_file());
    // a second run finds every trial done and runs none
    let again = handclasp(&args);
    std::fs::remove_file(&cell).unwrap();
    assert_eq!(again.status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(dir.join("trials.jsonl")).unwrap(), trials);
}

#[test]
fn a_cell_plan_designs_every_pair_in_the_readings_format() {
    let cell = short_cell("cellplan");
    let dir = scratch("cell-plan");
    let (csv, json) = (dir.join("plan.csv"), dir.join("plan.json"));
    let out = handclasp(&[
        "plan",
        cell.to_str().unwrap(),
        "--candidates",
        "300",
        "--out",
        csv.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    std::fs::remove_file(&cell).unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("each pair's clasps designed for its own base transform"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("clasp,pair,ur5e.shoulder_pan_joint,"), "{text}");
    assert_eq!(text.lines().count(), 1 + 3 * 4, "{text}");
    for pair in ["kr6/ur5e", "ur5e_c/ur5e", "ur5e_c/kr6"] {
        assert_eq!(text.lines().filter(|l| l.contains(&format!(",{pair},"))).count(), 4, "{pair}: {text}");
    }
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["design"], "per pair");
    for p in doc["pairs"].as_array().unwrap() {
        assert_eq!(p["clasps"].as_array().unwrap().len(), 4, "{p}");
        assert!(p["predicted_1sigma"]["translation_rss_mm"].as_f64().unwrap() > 0.0, "{p}");
    }
    // the plan's rows read back as the cell's readings
    let back = handclasp(&["calibrate", "--cell", CELL, "--readings", csv.to_str().unwrap()]);
    assert!(back.status.code().is_some_and(|c| c <= 1), "{}", String::from_utf8_lossy(&back.stderr));
}

/// The coordination a cell's model gives between two robots of a synthetic cell (no physics,
/// no wind-up): both robots sent through `chain_probe` / `chain_gripper` and `probe_from_gripper`
/// to held-out points of the pair's box; the gap between their true TCPs (rms, m).
fn coordination_rms(
    cell: &handclasp::scene::cell::Cell,
    k: usize,
    chain_probe: &handclasp::kinematics::Chain,
    chain_gripper: &handclasp::kinematics::Chain,
    probe_from_gripper: &Isometry3<f64>,
) -> f64 {
    use handclasp::kinematics::{JointCorrections, reach};
    let truth = true_bases(cell).unwrap();
    let pair = &cell.pairs[k];
    let true_chain = |r: usize, model: &handclasp::kinematics::RobotModel| {
        let t = cell.robots[r].truth.as_ref().unwrap();
        model.chain.corrected(&JointCorrections {
            zero_offsets: t.zero_offsets_rad.clone(),
            link_lengths_m: t.link_length_errors_m.clone(),
            compliance_rad_per_nm: vec![0.0; model.chain.dof()],
        })
    };
    let (p, g) = (&cell.robots[pair.probe], &cell.robots[pair.gripper]);
    let (tp, tg) =
        (true_chain(pair.probe, p.probe.as_ref().unwrap()), true_chain(pair.gripper, g.gripper.as_ref().unwrap()));
    let true_pfg = truth[pair.probe].inverse() * truth[pair.gripper];
    let (lo, hi) = pair.clasp_box.unwrap();
    let mut sum = 0.0;
    let mut n = 0;
    for i in 0..5 {
        for j in 0..5 {
            let f = |a: f64, b: f64, t: f64| a + (b - a) * t;
            let point =
                nalgebra::Point3::new(f(lo.x, hi.x, i as f64 / 4.0), f(lo.y, hi.y, j as f64 / 4.0), f(lo.z, hi.z, 0.5));
            let home_p = &p.truth.as_ref().unwrap().home;
            let home_g = &g.truth.as_ref().unwrap().home;
            let (Some(qp), Some(qg)) = (
                reach(chain_probe, &point, home_p),
                reach(chain_gripper, &probe_from_gripper.inverse().transform_point(&point), home_g),
            ) else {
                continue;
            };
            // encoders at q: the true links at q minus the true zero offsets, as `corrected` models
            let a = tp.base_from_tip(&qp).translation.vector;
            let b = true_pfg.transform_point(&nalgebra::Point3::from(tg.base_from_tip(&qg).translation.vector));
            sum += (a - b.coords).norm_squared();
            n += 1;
        }
    }
    assert!(n >= 10, "pair {k}: {n} held-out points reached");
    (sum / n as f64).sqrt()
}

#[test]
fn identification_across_the_pairs_explains_noise_free_clasps_and_coordinates_every_pair() {
    use handclasp::calib::ParamSet;
    use handclasp::cell::identify_cell;
    let cell = load_cell(Path::new(CELL)).unwrap();
    let set = ParamSet { zero_offsets: true, link_lengths: true, compliance: false };
    // noise-free with the stated kinematic errors: the identified model explains every clasp
    let exact = SyntheticNoise { misalignment_m: 0.0, encoder_rad: 0.0, kinematic_errors: true };
    let readings = synthetic(&cell, 3, &exact).unwrap();
    let cal = calibrate_cell(&problem(&cell, &readings, None).unwrap(), &CellOptions::default()).unwrap();
    let x0: Vec<Isometry3<f64>> = cal.bases.iter().map(|b| b.reference_from_base).collect();
    let id = identify_cell(&cell, &readings, set, &x0).unwrap();
    eprintln!(
        "noise-free: base-only scale {:.3e} m, identified {:.3e} m, {} estimated, {} held, {} passes",
        cal.pooled_scale_m,
        id.scale_m,
        id.estimated.len(),
        id.held.len(),
        id.passes
    );
    assert!(cal.pooled_scale_m > 1e-5, "the kinematic errors show without identification");
    assert!(id.scale_m < 1e-9 && id.pair_rms_m.iter().all(|r| *r < 1e-8), "{:?}", id.pair_rms_m);
    // every robot's first joint is held (its base absorbs it), the reference's too
    for r in 0..3 {
        let first = &cell.robots[r].joints[0];
        assert!(id.held.iter().any(|p| p.robot == r && &p.joint == first), "robot {r}: {:?}", id.held);
    }
    // every pair coordinates through the identified chains and bases: noise-free, to 1 um
    for (k, pair) in cell.pairs.iter().enumerate() {
        let (p, g) = (pair.probe, pair.gripper);
        let cp = id.chain(&cell, p, cell.robots[p].probe.as_ref().unwrap());
        let cg = id.chain(&cell, g, cell.robots[g].gripper.as_ref().unwrap());
        let pfg = id.bases[p].inverse() * id.bases[g];
        let e = coordination_rms(&cell, k, &cp, &cg, &pfg);
        let nominal = coordination_rms(
            &cell,
            k,
            &cell.robots[p].probe.as_ref().unwrap().chain,
            &cell.robots[g].gripper.as_ref().unwrap().chain,
            &(cal.bases[p].reference_from_base.inverse() * cal.bases[g].reference_from_base),
        );
        eprintln!("pair {k}: coordination identified {:.4} mm, base-only {:.4} mm", e * 1e3, nominal * 1e3);
        assert!(e < 1e-6, "pair {k}: {e} m");
        assert!(nominal > 1e-5, "pair {k}: base-only {nominal} m");
    }
}

#[test]
fn identification_across_the_pairs_flags_no_clean_pair_and_brings_every_pair_to_the_clasp_noise() {
    use handclasp::calib::ParamSet;
    use handclasp::cell::identify_cell;
    let cell = load_cell(Path::new(CELL)).unwrap();
    let set = ParamSet { zero_offsets: true, link_lengths: true, compliance: false };
    let noise = SyntheticNoise::default();
    let (mut flagged, mut worst) = (0, 0.0f64);
    for seed in 1..=10 {
        let readings = synthetic(&cell, seed, &noise).unwrap();
        let cal = calibrate_cell(&problem(&cell, &readings, None).unwrap(), &CellOptions::default()).unwrap();
        let x0: Vec<Isometry3<f64>> = cal.bases.iter().map(|b| b.reference_from_base).collect();
        let id = identify_cell(&cell, &readings, set, &x0).unwrap();
        flagged += id.pair_checks.iter().filter(|c| c.flagged).count();
        assert!(id.suspect_pair.is_none());
        // 10 um of misalignment per axis and the encoders' noise: the scale comes down to them
        worst = worst.max(id.scale_m);
    }
    eprintln!("10 seeds: {flagged} of 30 clean pairs flagged after identification, worst scale {:.4} mm", worst * 1e3);
    assert_eq!(flagged, 0);
    // the per-axis scale of the clasps' 10 um misalignment with the encoders' half count
    assert!(worst < 15e-6, "{worst}");
}

#[test]
fn a_real_cell_identifies_every_robot_across_its_pairs_from_the_command_line() {
    let dir = scratch("cell-identify");
    let (readings, json) = (dir.join("readings.csv"), dir.join("cell.json"));
    let out = handclasp(&["cell-readings", CELL, "--seed", "4", "--out", readings.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = handclasp(&[
        "calibrate",
        "--cell",
        CELL,
        "--readings",
        readings.to_str().unwrap(),
        "--identify",
        "joint-offsets,link-lengths",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("identification across the pairs: 26 parameters estimated, 10 held"), "{stdout}");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let id = &doc["identification"];
    assert_eq!(id["pairs"].as_array().unwrap().len(), 3, "{id}");
    // the synthetic clasps' 10 um misalignment and encoder noise: the identified scale is theirs
    assert!(id["residual_scale_mm"].as_f64().unwrap() < 0.015, "{id}");
    assert!(doc["identified_bases"]["kr6"]["translation_m"].is_array(), "{doc}");
    // compliances are refused across pairs, naming the flag
    let out = handclasp(&[
        "calibrate",
        "--cell",
        CELL,
        "--readings",
        readings.to_str().unwrap(),
        "--identify",
        "joint-compliance",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("compliances are not identified across"));
}
