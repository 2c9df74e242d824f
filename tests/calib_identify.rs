//! Kinematic identification from clasp readings: synthetic readings through the true chains
//! (no physics), so the truth of every parameter is known.

use handclasp::calib::{IdentifyOptions, JointClasp, ParamKind, ParamSet, Side, identify};
use handclasp::kinematics::{ChainSpec, JointCorrections, RobotModel, SyntheticRobot, clasp_readings};
use nalgebra::{Isometry3, Point3};
use rand::Rng;

use crate::common::rng;

/// The default cell's robots, home configurations and true base transform.
pub struct Cell {
    pub a: RobotModel,
    pub b: RobotModel,
    pub home_a: Vec<f64>,
    pub home_b: Vec<f64>,
    pub truth: Isometry3<f64>,
}

pub fn default_cell() -> Cell {
    let scene = handclasp::scene::load_scene(std::path::Path::new("scenes/default.toml"), &[]).unwrap();
    let load =
        |r: &handclasp::scene::RobotSpec| RobotModel::load(&r.arm, Some(&r.tool), &ChainSpec::default()).unwrap();
    Cell {
        a: load(&scene.a),
        b: load(&scene.b),
        home_a: scene.a.home.clone(),
        home_b: scene.b.home.clone(),
        truth: scene.truth_base_a_from_base_b(),
    }
}

/// `n` clasps at random points of the default clasp box, from start configurations whose
/// wrists are turned at random (so every wrist joint is exercised), noise-free.
pub fn synthetic_clasps(
    cell: &Cell,
    ta: &JointCorrections,
    tb: &JointCorrections,
    n: usize,
    seed: u64,
) -> Vec<JointClasp> {
    let mut r = rng(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let p = Point3::new(r.random_range(0.45..0.75), r.random_range(-0.2..0.2), r.random_range(0.25..0.5));
        let mut qa = cell.home_a.clone();
        let mut qb = cell.home_b.clone();
        for k in 3..6 {
            qa[k] += r.random_range(-0.8..0.8);
            qb[k] += r.random_range(-0.8..0.8);
        }
        let got = clasp_readings(
            SyntheticRobot { nominal: &cell.a.chain, truth: ta },
            SyntheticRobot { nominal: &cell.b.chain, truth: tb },
            &cell.truth,
            &[p],
            &[(qa, qb)],
        );
        if let Some(Some((q_a, q_b))) = got.into_iter().next() {
            out.push(JointClasp { id: format!("c{}", out.len() + 1), q_a, q_b, torques: None });
        }
    }
    out
}

fn offsets(v: &[f64]) -> JointCorrections {
    JointCorrections {
        zero_offsets: v.iter().map(|d| d.to_radians()).collect(),
        link_lengths_m: vec![0.0; v.len()],
        compliance_rad_per_nm: vec![0.0; v.len()],
    }
}

#[test]
fn noise_free_offsets_on_identifiable_joints_are_recovered_to_1e_9() {
    let cell = default_cell();
    let ta = offsets(&[0.0, -0.015, 0.020, -0.010, 0.015, 0.0]);
    let tb = offsets(&[0.0, 0.010, -0.018, 0.012, -0.010, 0.0]);
    let clasps = synthetic_clasps(&cell, &ta, &tb, 30, 1);
    let opts = IdentifyOptions { params: "joint-offsets".parse::<ParamSet>().unwrap(), ..Default::default() };
    let id = identify(&clasps, &cell.a.chain, &cell.b.chain, &opts).unwrap();
    for p in &id.params {
        println!("{:?} {} {:.3e} {:?} {}", p.param.side, p.joint_name, p.value, p.sigma, p.identifiable);
    }
    for u in &id.unidentifiable {
        println!("{}: {}", u.parameter, u.reason);
    }
    println!("sv {:?} min {}", id.singular_values, id.min_clasps);
    let x = id.calibration.base_a_from_base_b;
    let (rot, trans) = handclasp::calib::forms::transform_error(&x, &cell.truth);
    println!("base error {rot:.3e} rad {trans:.3e} m");
    for (k, (e, t)) in id.corrections_a.zero_offsets.iter().zip(&ta.zero_offsets).enumerate() {
        println!("a{k} {e:.3e} vs {t:.3e}");
    }
    for (k, (e, t)) in id.corrections_b.zero_offsets.iter().zip(&tb.zero_offsets).enumerate() {
        println!("b{k} {e:.3e} vs {t:.3e}");
    }
    assert!(rot < 1e-9 && trans < 1e-9);
}

#[test]
fn an_offset_on_a_first_joint_is_flagged_and_absorbed_as_the_report_says() {
    let cell = default_cell();
    let ta = offsets(&[0.010, -0.015, 0.020, -0.010, 0.015, 0.0]);
    let tb = offsets(&[0.0, 0.010, -0.018, 0.012, -0.010, 0.0]);
    let clasps = synthetic_clasps(&cell, &ta, &tb, 30, 2);
    let opts = IdentifyOptions { params: "joint-offsets".parse::<ParamSet>().unwrap(), ..Default::default() };
    let id = identify(&clasps, &cell.a.chain, &cell.b.chain, &opts).unwrap();
    let pan = id.unidentifiable.iter().find(|u| u.parameter == "a.shoulder_pan_joint.zero_offset").expect("flagged");
    assert!(pan.structural, "{}", pan.reason);
    assert!(pan.reason.contains("first joint"), "{}", pan.reason);
    // What the report says the estimate absorbs per radian, times the true offset, is the base error.
    let d = ta.zero_offsets[0];
    let w = nalgebra::Vector3::new(pan.absorbed_by_base[0], pan.absorbed_by_base[1], pan.absorbed_by_base[2]) * d;
    let dt = nalgebra::Vector3::new(pan.absorbed_by_base[3], pan.absorbed_by_base[4], pan.absorbed_by_base[5]) * d;
    let predicted = Isometry3::from_parts(
        nalgebra::Translation3::from(cell.truth.translation.vector + dt),
        nalgebra::UnitQuaternion::from_scaled_axis(w) * cell.truth.rotation,
    );
    let x = id.calibration.base_a_from_base_b;
    let (rot, trans) = handclasp::calib::forms::transform_error(&x, &predicted);
    // First order in d = 1.7e-4 rad: the second-order term is d^2 |t| / 2 = 1.9e-8 m at |t| = 1.2 m.
    assert!(rot < 1e-9 && trans < 5e-8, "{rot:.3e} rad {trans:.3e} m from the report's prediction");
    let (rot_truth, _) = handclasp::calib::forms::transform_error(&x, &cell.truth);
    assert!((rot_truth - d.abs()).abs() < 1e-9, "the base turned by the offset: {rot_truth:.3e} vs {d:.3e}");
    // The identifiable offsets are still recovered exactly.
    for (k, (e, t)) in id.corrections_a.zero_offsets.iter().zip(&ta.zero_offsets).enumerate().skip(1).take(4) {
        assert!((e - t).abs() < 1e-9, "a joint {k}: {e:.3e} vs {t:.3e}");
    }
    for (k, (e, t)) in id.corrections_b.zero_offsets.iter().zip(&tb.zero_offsets).enumerate().skip(1).take(4) {
        assert!((e - t).abs() < 1e-9, "b joint {k}: {e:.3e} vs {t:.3e}");
    }
}

#[test]
fn noise_free_offsets_and_link_lengths_are_recovered_where_identifiable() {
    let cell = default_cell();
    let mm = |v: [f64; 6]| v.iter().map(|x| x * 1e-3).collect::<Vec<_>>();
    let ta = JointCorrections {
        zero_offsets: offsets(&[0.0, -0.015, 0.020, -0.010, 0.015, 0.0]).zero_offsets,
        link_lengths_m: mm([0.0, 0.0, 0.20, 0.05, -0.05, 0.05]),
        compliance_rad_per_nm: vec![0.0; 6],
    };
    let tb = JointCorrections {
        zero_offsets: offsets(&[0.0, 0.010, -0.018, 0.012, -0.010, 0.0]).zero_offsets,
        link_lengths_m: mm([0.0, 0.15, -0.10, 0.05, 0.10, -0.05]),
        compliance_rad_per_nm: vec![0.0; 6],
    };
    // Which parameters the model can determine does not depend on their values: find them,
    // then put the truth's errors only there (a held parameter is absorbed, see above).
    let opts =
        IdentifyOptions { params: "joint-offsets,link-lengths".parse::<ParamSet>().unwrap(), ..Default::default() };
    let probe = synthetic_clasps(&cell, &JointCorrections::zero(6), &JointCorrections::zero(6), 30, 3);
    let held = identify(&probe, &cell.a.chain, &cell.b.chain, &opts).unwrap();
    let (mut ta, mut tb) = (ta, tb);
    for p in held.params.iter().filter(|p| !p.identifiable) {
        let c = if p.param.side == Side::A { &mut ta } else { &mut tb };
        match p.param.kind {
            ParamKind::ZeroOffset => c.zero_offsets[p.param.joint] = 0.0,
            ParamKind::LinkLength => c.link_lengths_m[p.param.joint] = 0.0,
            ParamKind::Compliance => c.compliance_rad_per_nm[p.param.joint] = 0.0,
        }
    }
    let clasps = synthetic_clasps(&cell, &ta, &tb, 30, 3);
    let id = identify(&clasps, &cell.a.chain, &cell.b.chain, &opts).unwrap();
    let x = id.calibration.base_a_from_base_b;
    let (rot, trans) = handclasp::calib::forms::transform_error(&x, &cell.truth);
    assert!(rot < 1e-9 && trans < 1e-9, "base {rot:.3e} rad {trans:.3e} m");
    for p in &id.params {
        let t = match (p.param.side, p.param.kind) {
            (Side::A, ParamKind::ZeroOffset) => ta.zero_offsets[p.param.joint],
            (Side::A, _) => ta.link_lengths_m[p.param.joint],
            (_, ParamKind::ZeroOffset) => tb.zero_offsets[p.param.joint],
            _ => tb.link_lengths_m[p.param.joint],
        };
        assert!(
            (p.value - t).abs() < 1e-9,
            "{:?} {} {:?}: {:.4e} vs {:.4e}",
            p.param.side,
            p.joint_name,
            p.param.kind,
            p.value,
            t
        );
    }
    // Held: both first joints' offsets and lengths, both TCP-axis joints' offsets, and (a
    // near-scale of the two arms) one length the others and the base take up.
    let held_names: Vec<&str> = id.unidentifiable.iter().map(|u| u.parameter.as_str()).collect();
    for name in [
        "a.shoulder_pan_joint.zero_offset",
        "a.shoulder_pan_joint.link_length",
        "a.wrist_3_joint.zero_offset",
        "b.joint_a1.zero_offset",
        "b.joint_a1.link_length",
        "b.joint_a6.zero_offset",
    ] {
        assert!(held_names.contains(&name), "{name} not in {held_names:?}");
    }
    assert!(held_names.len() <= 8, "{held_names:?}");
}

/// Coverage of the reported 1-sigma intervals of the base transform's six components over
/// `trials` seeded trials: kinematic errors drawn from the stated prior on every joint of both
/// robots (identifiable or not) at `kin_scale` times the prior, `n` clasps, and `s_point` per-axis
/// point noise on each side; returns the coverage and the trials the residual test warned in.
fn coverage(params: &str, prior: bool, n: usize, trials: u64, s_point: f64, kin_scale: f64) -> (f64, usize) {
    use handclasp::calib::KinematicPrior;
    use handclasp::kinematics::reach;
    use rand_distr::{Distribution, Normal};
    let cell = default_cell();
    let (s_off, s_len) = (0.015f64.to_radians(), 0.1e-3);
    let opts = IdentifyOptions {
        params: params.parse::<ParamSet>().unwrap(),
        prior: prior.then_some(KinematicPrior {
            zero_offset_sigma_rad: s_off,
            link_length_sigma_m: s_len,
            compliance_sigma_rad_per_nm: None,
        }),
        ..Default::default()
    };
    let (mut inside, mut total, mut warned) = (0, 0, 0);
    for trial in 0..trials {
        let mut r = rng(1000 + trial);
        let mut draw = |s: f64| kin_scale * Normal::new(0.0, s).unwrap().sample(&mut r);
        let mut truth = |chain: &handclasp::kinematics::Chain| JointCorrections {
            zero_offsets: (0..6).map(|_| draw(s_off)).collect(),
            link_lengths_m: (0..6).map(|j| if chain.link_direction(j).is_some() { draw(s_len) } else { 0.0 }).collect(),
            compliance_rad_per_nm: vec![0.0; 6],
        };
        let (ta, tb) = (truth(&cell.a.chain), truth(&cell.b.chain));
        let (ca, cb) = (cell.a.chain.corrected(&ta), cell.b.chain.corrected(&tb));
        let mut clasps = Vec::new();
        let mut r = rng(5000 + trial);
        let noise = Normal::new(0.0, s_point).unwrap();
        while clasps.len() < n {
            let p = Point3::new(r.random_range(0.45..0.75), r.random_range(-0.2..0.2), r.random_range(0.25..0.5));
            let (mut qa, mut qb) = (cell.home_a.clone(), cell.home_b.clone());
            for k in 3..6 {
                qa[k] += r.random_range(-0.8..0.8);
                qb[k] += r.random_range(-0.8..0.8);
            }
            // each side's measured point is off the true clasp point by its own noise
            let ea = nalgebra::Vector3::from_fn(|_, _| noise.sample(&mut r));
            let eb = nalgebra::Vector3::from_fn(|_, _| noise.sample(&mut r));
            let (Some(q_a), Some(q_b)) =
                (reach(&ca, &(p + ea), &qa), reach(&cb, &cell.truth.inverse_transform_point(&(p + eb)), &qb))
            else {
                continue;
            };
            clasps.push(JointClasp { id: format!("c{}", clasps.len() + 1), q_a, q_b, torques: None });
        }
        let id = identify(&clasps, &cell.a.chain, &cell.b.chain, &opts).unwrap();
        if id.calibration.warnings.iter().any(|w| matches!(w, handclasp::calib::Warning::UnmodelledKinematics { .. })) {
            warned += 1;
        }
        let x = id.calibration.base_a_from_base_b;
        let omega = (cell.truth.rotation * x.rotation.inverse()).scaled_axis();
        let dt = cell.truth.translation.vector - x.translation.vector;
        let cov = id.calibration.uncertainty.covariance;
        for k in 0..6 {
            let e = if k < 3 { omega[k] } else { dt[k - 3] };
            inside += usize::from(e.abs() <= cov[(k, k)].sqrt());
            total += 1;
        }
    }
    (inside as f64 / total as f64, warned)
}

#[test]
fn reported_sigmas_cover_the_truth_68_percent_of_the_time_with_a_kinematic_prior() {
    // 100 trials x 6 components; the 1-sigma coverage of a correct Gaussian is 68.3%, and the
    // binomial sd of 600 (correlated by threes) samples is about 2.6%: the band is 68% +- 5%.
    for (params, n) in [("none", 12), ("none", 30), ("joint-offsets,link-lengths", 30)] {
        let (c, _) = coverage(params, true, n, 100, 0.1e-3, 1.0);
        println!("{params} n={n}: coverage {:.1}%", c * 100.0);
        assert!((0.63..=0.73).contains(&c), "{params}, {n} clasps: 1-sigma coverage {:.1}%", c * 100.0);
    }
}

#[test]
fn without_a_prior_the_residual_test_flags_kinematic_error_where_it_dominates() {
    // The testbed's case: kinematic error well above the point noise (0.02 mm per axis).
    let (c, warned) = coverage("none", false, 30, 40, 0.02e-3, 1.0);
    println!("kinematic error dominant, no prior: coverage {:.1}%, warned in {warned}/40", c * 100.0);
    assert!(c < 0.4, "overconfident as expected: coverage {:.1}%", c * 100.0);
    assert!(warned >= 36, "the residual test fired in only {warned} of 40 trials");
    // No kinematic error: the base-only sigma is right and the test stays quiet (p < 1e-3 each).
    let (c, warned) = coverage("none", false, 30, 40, 0.1e-3, 0.0);
    println!("no kinematic error, no prior: coverage {:.1}%, warned in {warned}/40", c * 100.0);
    assert!((0.60..=0.76).contains(&c), "coverage {:.1}%", c * 100.0);
    assert!(warned <= 1, "false alarms in {warned} of 40 trials");
}

fn write_synthetic(dir: &std::path::Path, clasps: &[JointClasp], cell: &Cell) -> String {
    use handclasp::data::{ClaspReading, JointReadings, write_readings};
    let names = |m: &RobotModel| m.chain.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    let r = JointReadings {
        clasps: clasps
            .iter()
            .map(|c| ClaspReading { id: c.id.clone(), line: 0, q_a: c.q_a.clone(), q_b: c.q_b.clone() })
            .collect(),
    };
    let p = dir.join("readings.csv");
    std::fs::write(&p, write_readings(&r, &names(&cell.a), &names(&cell.b))).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn calibrate_identify_writes_the_identified_block_and_corrected_urdfs_that_fk_and_calibrate_accept() {
    use crate::cli_calibrate::{handclasp, scratch};
    let cell = default_cell();
    let ta = offsets(&[0.0, -0.015, 0.020, -0.010, 0.015, 0.0]);
    let tb = offsets(&[0.0, 0.010, -0.018, 0.012, -0.010, 0.0]);
    let clasps = synthetic_clasps(&cell, &ta, &tb, 30, 7);
    let dir = scratch("identify-cli");
    let readings = write_synthetic(&dir, &clasps, &cell);
    let (json, urdf_a, urdf_b) = (dir.join("id.json"), dir.join("a.urdf"), dir.join("b.urdf"));
    let out = handclasp(&[
        "calibrate",
        "--scene",
        "scenes/default.toml",
        "--readings",
        &readings,
        "--identify",
        "joint-offsets",
        "--json",
        json.to_str().unwrap(),
        "--write-urdf-a",
        urdf_a.to_str().unwrap(),
        "--write-urdf-b",
        urdf_b.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("identified joint-offsets with the base transform: 8 parameters"), "{stdout}");
    assert!(stdout.contains("held at zero"), "{stdout}");
    // the pendant's view: degrees per joint
    assert!(stdout.contains("elbow_joint") && stdout.contains("+0.0200 ±"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let id = &v["identified"];
    let joints = id["a"]["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 6);
    assert_eq!(joints[0]["name"], "shoulder_pan_joint");
    assert_eq!(joints[0]["identifiable"], false);
    assert!(joints[0]["zero_offset_rad_1sigma"].is_null());
    assert!((joints[2]["zero_offset_rad"].as_f64().unwrap() - 0.020f64.to_radians()).abs() < 1e-9);
    let held: Vec<&str> =
        id["unidentifiable"].as_array().unwrap().iter().map(|u| u["parameters"][0].as_str().unwrap()).collect();
    assert!(held.contains(&"a.wrist_3_joint.zero_offset") && held.contains(&"b.joint_a1.zero_offset"), "{held:?}");
    assert!(id["singular_values"].as_array().unwrap().len() >= 18);
    // The corrected URDFs: their nominal FK at the readings is the true robots', so a plain
    // base-only calibration through them recovers the truth from the same readings.
    for (written, truth, model) in [(&urdf_a, &ta, &cell.a), (&urdf_b, &tb, &cell.b)] {
        let corrected = RobotModel::load(written, model.tool_path.as_deref(), &ChainSpec::default()).unwrap();
        let q = if std::ptr::eq(model, &cell.a) { clasps[0].q_a.clone() } else { clasps[0].q_b.clone() };
        let want = model.chain.corrected(truth).base_from_tip(&q);
        let got = corrected.chain.base_from_tip(&q);
        assert!((want.translation.vector - got.translation.vector).norm() < 1e-12, "{}", written.display());
    }
    let again = handclasp(&[
        "calibrate",
        "--robot-a",
        urdf_a.to_str().unwrap(),
        "--tool-a",
        "robots/probe.urdf",
        "--robot-b",
        urdf_b.to_str().unwrap(),
        "--tool-b",
        "robots/gripper.urdf",
        "--readings",
        &readings,
        "--json",
        dir.join("again.json").to_str().unwrap(),
    ]);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("again.json")).unwrap()).unwrap();
    let t: Vec<f64> =
        v["base_a_from_base_b"]["translation_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let err = (nalgebra::Vector3::new(t[0], t[1], t[2]) - cell.truth.translation.vector).norm();
    assert!(err < 1e-9, "base through the corrected URDFs is off by {err:.3e} m");
    let fk = handclasp(&[
        "fk",
        "--urdf",
        urdf_a.to_str().unwrap(),
        "--tool",
        "robots/probe.urdf",
        "--q",
        "0,-1.57,1.57,-1.57,-1.57,0",
    ]);
    assert!(fk.status.success(), "fk refuses the corrected URDF: {}", String::from_utf8_lossy(&fk.stderr));
}

#[test]
fn identification_refuses_bad_requests_with_clear_errors() {
    use crate::cli_calibrate::{handclasp, scratch};
    let cell = default_cell();
    let z = JointCorrections::zero(6);
    let dir = scratch("identify-bad");
    let few = synthetic_clasps(&cell, &z, &z, 5, 8);
    let readings = write_synthetic(&dir, &few, &cell);
    let base = ["calibrate", "--scene", "scenes/default.toml", "--readings", &readings];
    let run = |extra: &[&str]| {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        let out = handclasp(&args);
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (code, err) = run(&["--identify", "joint-offsets,link-lengths"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("needs at least") && err.contains("got 5"), "{err}");
    let (code, err) = run(&["--identify", "joint-angles"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("unknown parameter set `joint-angles`"), "{err}");
    let (code, err) = run(&["--joint-stiffness-nm-per-rad=-5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--joint-stiffness-nm-per-rad must be a positive number"), "{err}");
    let (code, err) = run(&["--offset-sigma-deg=-1"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--offset-sigma-deg"), "{err}");
    let out = handclasp(&["calibrate", "--points", "tests/data/example_points.csv", "--identify", "joint-offsets"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("need joint readings"));
    // a clasp whose readings are NaN is named
    let mut bad = few.clone();
    bad[2].q_b[3] = f64::NAN;
    let opts = IdentifyOptions::default();
    let e = identify(&bad, &cell.a.chain, &cell.b.chain, &opts).unwrap_err().to_string();
    assert!(e.contains("clasp `c3`") && e.contains("robot B"), "{e}");
}

#[test]
fn noise_free_joint_compliance_is_recovered_from_the_holding_torques() {
    use handclasp::kinematics::GravityModel;
    let cell = default_cell();
    let (ga, gb) = (GravityModel::new(&cell.a), GravityModel::new(&cell.b));
    let g_a = nalgebra::Vector3::new(0.0, 0.0, -9.81);
    let g_b = cell.truth.rotation.inverse() * g_a;
    // 200 kN m/rad gearboxes on the joints that carry the arms' weight
    let c = 5e-6;
    let mut ta = offsets(&[0.0, -0.015, 0.020, -0.010, 0.015, 0.0]);
    let mut tb = offsets(&[0.0, 0.010, -0.018, 0.012, -0.010, 0.0]);
    ta.compliance_rad_per_nm = vec![0.0, c, c, 0.0, 0.0, 0.0];
    tb.compliance_rad_per_nm = vec![0.0, c, c, 0.0, 0.0, 0.0];
    // the synthetic readings put the link values where the truth's offsets and lengths need
    // them; the gearbox then winds up by compliance x holding torque on top
    let mut clasps = synthetic_clasps(
        &cell,
        &JointCorrections { compliance_rad_per_nm: vec![0.0; 6], ..ta.clone() },
        &JointCorrections { compliance_rad_per_nm: vec![0.0; 6], ..tb.clone() },
        30,
        11,
    );
    for k in &mut clasps {
        let (tau_a, tau_b) = (ga.holding_torques(&k.q_a, &g_a), gb.holding_torques(&k.q_b, &g_b));
        // encoder = link + c tau (tau evaluated at the link values, as the model does)
        k.q_a = k.q_a.iter().zip(&tau_a).zip(&ta.compliance_rad_per_nm).map(|((q, t), c)| q + c * t).collect();
        k.q_b = k.q_b.iter().zip(&tau_b).zip(&tb.compliance_rad_per_nm).map(|((q, t), c)| q + c * t).collect();
        k.torques = Some((tau_a, tau_b));
    }
    let opts =
        IdentifyOptions { params: "joint-offsets,joint-compliance".parse::<ParamSet>().unwrap(), ..Default::default() };
    let id = identify(&clasps, &cell.a.chain, &cell.b.chain, &opts).unwrap();
    let (rot, trans) = handclasp::calib::forms::transform_error(&id.calibration.base_a_from_base_b, &cell.truth);
    assert!(rot < 1e-9 && trans < 1e-9, "base {rot:.3e} rad {trans:.3e} m");
    for (side, truth) in [(Side::A, &ta), (Side::B, &tb)] {
        for j in 1..3 {
            let got = id.corrections(side).compliance_rad_per_nm[j];
            assert!((got - c).abs() < 1e-9 * c.max(1.0), "{side:?} joint {j}: {got:.4e} vs {c:.1e}");
            assert!((id.corrections(side).zero_offsets[j] - truth.zero_offsets[j]).abs() < 1e-9);
        }
    }
    // without the torques, compliance cannot be asked for
    let mut bare = clasps.clone();
    bare[4].torques = None;
    let e = identify(&bare, &cell.a.chain, &cell.b.chain, &opts).unwrap_err().to_string();
    assert!(e.contains("clasp `c5`") && e.contains("joint torques"), "{e}");
}
