//! The real-robot path end to end: URDFs and joint readings in, base transform out.
//! Synthetic round trip: a known `base_a_from_base_b`, random reachable clasp points, A's
//! configurations and B's from IK on each nominal model, readings written to CSV, then
//! `handclasp calibrate --readings`.

use std::f64::consts::FRAC_PI_2;
use std::path::Path;

use handclasp::calib::forms;
use handclasp::data::{ClaspReading, JointReadings, write_readings};
use handclasp::kinematics::{IkOptions, RobotModel, solve_ik};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::cli_calibrate::{handclasp, scratch};
use crate::common::rng;
use crate::kinematics_models::load;

pub const UR_HOME: [f64; 6] = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];
pub const KR_HOME: [f64; 6] = [0.0, -FRAC_PI_2, FRAC_PI_2, 0.0, 1.0, 0.0];

/// The example transform of tests/data (README.md there).
pub fn example_truth() -> Isometry3<f64> {
    forms::from_xyz_rpy([1.2, 0.15, 0.02], [(-0.8f64).to_radians(), 1.5f64.to_radians(), 150f64.to_radians()])
}

fn ik_position(m: &RobotModel, p: &Point3<f64>, seed: &[f64]) -> Option<Vec<f64>> {
    let target = Isometry3::from_parts(Translation3::from(p.coords), UnitQuaternion::identity());
    let opt = IkOptions { orientation_weight: 0.0, tolerance_m: 1e-12, ..Default::default() };
    let r = solve_ik(&m.chain, &target, seed, &opt);
    (r.converged && m.chain.within_limits(&r.q, 0.05)).then_some(r.q)
}

/// Readings of `n` clasps at random points of a box between the robots (exact, no noise).
pub fn synthetic_readings(
    a: &RobotModel,
    b: &RobotModel,
    truth: &Isometry3<f64>,
    n: usize,
    seed: u64,
) -> JointReadings {
    let mut rng = rng(seed);
    let mut clasps = Vec::new();
    while clasps.len() < n {
        let p = Point3::new(rng.random_range(0.4..0.7), rng.random_range(-0.2..0.2), rng.random_range(0.2..0.5));
        let Some(q_a) = ik_position(a, &p, &UR_HOME) else { continue };
        let Some(q_b) = ik_position(b, &truth.inverse_transform_point(&p), &KR_HOME) else { continue };
        clasps.push(ClaspReading { id: format!("{}", clasps.len() + 1), line: 0, q_a, q_b });
    }
    JointReadings { clasps }
}

fn names(m: &RobotModel) -> Vec<String> {
    m.chain.joints().iter().map(|j| j.name.clone()).collect()
}

fn robots() -> (RobotModel, RobotModel) {
    (
        load("robots/ur5e.urdf", Some("robots/probe.urdf"), None, None),
        load("robots/kr6r900sixx.urdf", Some("robots/gripper.urdf"), None, None),
    )
}

pub const ROBOT_FLAGS: [&str; 8] = [
    "--robot-a",
    "robots/ur5e.urdf",
    "--tool-a",
    "robots/probe.urdf",
    "--robot-b",
    "robots/kr6r900sixx.urdf",
    "--tool-b",
    "robots/gripper.urdf",
];

fn calibrate_file(readings: &Path, extra: &[&str]) -> (std::process::Output, Option<serde_json::Value>) {
    let json = readings.with_extension("json");
    let mut args = vec!["calibrate", "--readings", readings.to_str().unwrap(), "--json", json.to_str().unwrap()];
    args.extend_from_slice(&ROBOT_FLAGS);
    args.extend_from_slice(extra);
    let out = handclasp(&args);
    let v = std::fs::read_to_string(&json).ok().map(|t| serde_json::from_str(&t).unwrap());
    (out, v)
}

fn estimate(v: &serde_json::Value) -> Isometry3<f64> {
    let x = &v["base_a_from_base_b"];
    let f = |k: &str| -> Vec<f64> { x[k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect() };
    let (t, q) = (f("translation_m"), f("quaternion_wxyz"));
    forms::from_xyz_quaternion([t[0], t[1], t[2]], [q[0], q[1], q[2], q[3]])
}

#[test]
fn noise_free_readings_recover_the_transform() {
    let (a, b) = robots();
    let truth = example_truth();
    let readings = synthetic_readings(&a, &b, &truth, 12, 31);
    let dir = scratch("readings");
    let path = dir.join("exact.csv");
    std::fs::write(&path, write_readings(&readings, &names(&a), &names(&b))).unwrap();
    for method in ["gan-dai", "horn", "svd", "refined"] {
        let (out, v) = calibrate_file(&path, &["--method", method]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let (rot, trans) = forms::transform_error(&estimate(&v.unwrap()), &truth);
        // 1e-8: IK met 1e-12 m, and the CSV round-trips f64 exactly.
        assert!(rot < 1e-8 && trans < 1e-8, "{method}: {rot:e} rad {trans:e} m");
    }
}

/// Readings with Gaussian encoder noise `sigma_rad` on every joint of both robots.
pub fn noisy_readings(
    a: &RobotModel,
    b: &RobotModel,
    truth: &Isometry3<f64>,
    n: usize,
    seed: u64,
    sigma_rad: f64,
) -> JointReadings {
    let mut readings = synthetic_readings(a, b, truth, n, seed);
    let noise = Normal::new(0.0, sigma_rad).unwrap();
    let mut r = rng(seed ^ 0x5eed);
    for c in &mut readings.clasps {
        for v in c.q_a.iter_mut().chain(c.q_b.iter_mut()) {
            *v += noise.sample(&mut r);
        }
    }
    readings
}

#[test]
fn encoder_noise_stays_within_the_reported_uncertainty() {
    // 1e-4 rad of encoder noise per joint (about 0.06 mm at the TCP, not isotropic);
    // 40 seeded data sets of 12 clasps, sigma estimated from the residuals (30 degrees of
    // freedom, so errors follow roughly Student's t_30: 67.5% within 1 sigma, 94.5% within 2).
    // Over the 240 per-axis checks, the binomial standard errors are 3.0% and 1.5%; the
    // bounds below sit 3 standard errors out.
    let (a, b) = robots();
    let truth = example_truth();
    let dir = scratch("noisy");
    let (mut within1, mut within2, mut total) = (0, 0, 0);
    for set in 0..40 {
        let readings = noisy_readings(&a, &b, &truth, 12, 100 + set, 1e-4);
        let path = dir.join(format!("noisy{set}.csv"));
        std::fs::write(&path, write_readings(&readings, &names(&a), &names(&b))).unwrap();
        let (out, v) = calibrate_file(&path, &[]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v = v.unwrap();
        let est = estimate(&v);
        let omega: Vector3<f64> = (truth.rotation * est.rotation.inverse()).scaled_axis();
        let dt = truth.translation.vector - est.translation.vector;
        let u = &v["uncertainty"];
        for k in 0..3 {
            let sr = u["rotation_deg_1sigma"][k].as_f64().unwrap().to_radians();
            let st = u["translation_mm_1sigma"][k].as_f64().unwrap() * 1e-3;
            for z in [(omega[k] / sr).abs(), (dt[k] / st).abs()] {
                total += 1;
                within1 += usize::from(z <= 1.0);
                within2 += usize::from(z <= 2.0);
            }
        }
    }
    let (f1, f2) = (within1 as f64 / total as f64, within2 as f64 / total as f64);
    eprintln!("encoder noise: {:.1}% within 1 sigma, {:.1}% within 2 sigma ({total} checks)", 100.0 * f1, 100.0 * f2);
    assert!((0.585..=0.765).contains(&f1), "{:.1}% within 1 sigma", 100.0 * f1);
    assert!(f2 >= 0.90, "{:.1}% within 2 sigma", 100.0 * f2);
}

#[test]
fn example_readings_file_calibrates_near_its_truth() {
    let (out, v) = calibrate_file(Path::new("tests/data/example_readings.csv"), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (rot, trans) = forms::transform_error(&estimate(&v.unwrap()), &example_truth());
    // made with 1e-4 rad encoder noise: errors of a few 0.01 mm / 0.01 deg
    assert!(trans < 5e-4 && rot < 5e-4, "{rot:e} rad {trans:e} m");
}

fn drop_last_column(csv: &str) -> String {
    csv.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n").collect()
}

fn add_column(csv: &str, name: &str) -> String {
    csv.lines().enumerate().map(|(i, l)| format!("{l},{}\n", if i == 0 { name } else { "0" })).collect()
}

#[test]
fn bad_readings_exit_2_naming_line_and_column() {
    let (a, b) = robots();
    let readings = synthetic_readings(&a, &b, &example_truth(), 4, 5);
    let good = write_readings(&readings, &names(&a), &names(&b));
    let dir = scratch("badreadings");
    let cases = [
        ("missing", drop_last_column(&good), "missing column `b.joint_a6`"),
        ("extra", add_column(&good, "a.finger_1_joint"), "unexpected column `a.finger_1_joint`"),
        (
            "dup",
            good.replacen("a.elbow_joint", "a.shoulder_pan_joint", 1),
            "column `a.shoulder_pan_joint` appears twice",
        ),
        (
            "nan",
            {
                let mut l: Vec<String> = good.lines().map(String::from).collect();
                let mut f: Vec<String> = l[2].split(',').map(String::from).collect();
                f[3] = "NaN".into();
                l[2] = f.join(",");
                l.join("\n") + "\n"
            },
            ":3: column `a.elbow_joint`: `NaN` is not finite",
        ),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(format!("{name}.csv"));
        std::fs::write(&path, text).unwrap();
        let (out, _) = calibrate_file(&path, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(needle), "{name}: `{needle}` not in {stderr}");
    }
    // readings without robots
    let out = handclasp(&["calibrate", "--readings", "tests/data/example_readings.csv"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn fk_command_prints_and_writes_the_pose() {
    let dir = scratch("fk");
    let json = dir.join("fk.json");
    let out = handclasp(&[
        "fk",
        "--urdf",
        "robots/ur5e.urdf",
        "--base",
        "base",
        "--deg",
        "--q",
        "0,-90,0,-90,0,0",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // upright UR5e: tool0 straight up at z = d1 + a2 + a3 + d5 (the arm points up), y = -d4 - d6... from the DH table
    let t: Vec<f64> =
        v["base_from_tip"]["translation_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let expect = [0.0, -(0.1333 + 0.0996), 0.1625 + 0.425 + 0.3922 + 0.0997];
    for k in 0..3 {
        assert!((t[k] - expect[k]).abs() < 1e-9, "{t:?} vs {expect:?}");
    }
    assert_eq!(v["joints"].as_array().unwrap().len(), 6);
    let out = handclasp(&["fk", "--urdf", "robots/ur5e.urdf", "--q", "0,1,2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("3 values given"));
}

/// Regenerates tests/data/example_readings.csv (run with `--ignored`; the file is committed).
#[test]
#[ignore]
fn write_example_readings() {
    let (a, b) = robots();
    let readings = noisy_readings(&a, &b, &example_truth(), 12, 2011, 1e-4);
    let text = write_readings(&readings, &names(&a), &names(&b));
    std::fs::write("tests/data/example_readings.csv", text).unwrap();
}
