//! Clasp planning without physics: collision geometry, the design model against the
//! Cramér–Rao bound and Monte Carlo, the selection against exhaustive search, the scene's
//! errors, and the `plan` command.

use std::path::Path;

use handclasp::calib::{CalibOptions, ClaspPair, Method, calibrate, cramer_rao};
use handclasp::kinematics::{ChainSpec, RobotModel};
use handclasp::plan::design::{Criterion, Rows, Sums, select};
use handclasp::plan::{CellGeometry, DesignSettings, RobotGeometry, design_clasps, predict};
use handclasp::scene::{Scene, load_scene};
use nalgebra::{DMatrix, Isometry3, Matrix3, Point3};

use crate::cli_calibrate::handclasp;
use crate::common::{gauss3, rng};

fn scene(overrides: &[(&str, &str)]) -> Scene {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    load_scene(Path::new("scenes/default.toml"), &o).unwrap_or_else(|e| panic!("{e}"))
}

fn models(s: &Scene) -> (RobotModel, RobotModel) {
    let load = |r: &handclasp::scene::RobotSpec| {
        RobotModel::load(&r.arm, Some(&r.tool), &ChainSpec::default()).unwrap_or_else(|e| panic!("{e}"))
    };
    (load(&s.a), load(&s.b))
}

/// Isotropic clasp noise, no encoder noise, no prior: the design's covariance is then the
/// Cramér–Rao bound of the base-only problem.
const PURE_NOISE: [(&str, &str); 7] = [
    ("clasps.clasp_sigma_mm", "[0.02, 0.02, 0.02]"),
    ("clasps.clasp_offset_sigma_mm", "[0.0, 0.0, 0.0]"),
    ("sensors.encoder_counts_per_rev", "0.0"),
    ("sensors.encoder_noise_counts", "0.0"),
    ("calibration.joint_offset_sigma_deg", "0.0"),
    ("calibration.link_length_sigma_mm", "0.0"),
    ("calibration.joint_compliance_sigma_urad_per_nm", "0.0"),
];

fn designed(s: &Scene, a: &RobotModel, b: &RobotModel, count: usize, candidates: usize) -> handclasp::plan::Design {
    let mut settings = DesignSettings::from_settings(&s.plan_settings(), Criterion::D, count);
    settings.candidates = candidates;
    design_clasps(a, b, &s.plan_settings(), &settings, &[], &mut |_, _| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn clasp_q(d: &handclasp::plan::Design) -> Vec<(Vec<f64>, Vec<f64>)> {
    d.plans.iter().map(|p| (p.q_a.clone(), p.q_b_clasp().to_vec())).collect()
}

#[test]
fn plan_at_the_clasp_the_tools_are_as_far_apart_as_the_gripper_is_drawn() {
    // B's palm (a 30 mm box on the mount) and A's probe ball (r 15 mm) on the clasp axis,
    // the TCP 100 mm out: 100 - 30 - 15 = 55 mm at every planned clasp
    let s = scene(&[]);
    let (a, b) = models(&s);
    let d = designed(&s, &a, &b, 6, 300);
    let g = CellGeometry::new(
        RobotGeometry::new("A", &a, &Default::default(), Default::default()).unwrap(),
        RobotGeometry::new("B", &b, &Default::default(), Default::default()).unwrap(),
        s.nominal_base_a_from_base_b,
        s.controller.finger_open_m,
    );
    for p in &d.plans {
        let c = g.clearance(&p.q_a, p.q_b_clasp(), 1.0);
        assert!((c.tools_m - 0.055).abs() < 5e-4, "clasp {}: tools {} m apart", p.id, c.tools_m);
        assert!(
            c.distance_m >= s.design.clearance_m,
            "clasp {}: arms {} m apart ({} / {})",
            p.id,
            c.distance_m,
            c.link_a,
            c.link_b
        );
    }
}

#[test]
fn plan_overlapping_robots_have_no_clearance() {
    // B's base on A's base, both at home: their base links overlap
    let s = scene(&[]);
    let (a, b) = models(&s);
    let g = CellGeometry::new(
        RobotGeometry::new("A", &a, &Default::default(), Default::default()).unwrap(),
        RobotGeometry::new("B", &b, &Default::default(), Default::default()).unwrap(),
        Isometry3::identity(),
        0.012,
    );
    let c = g.clearance(&s.a.home, &s.b.home, 1.0);
    assert_eq!(c.distance_m, 0.0, "{c:?}");
    assert!(!c.keeps(0.0));
    // and 1 m apart along y, nothing nearer than the horizon is reported wrongly
    let apart = Isometry3::translation(0.0, 3.0, 0.0);
    let g = CellGeometry::new(
        RobotGeometry::new("A", &a, &Default::default(), Default::default()).unwrap(),
        RobotGeometry::new("B", &b, &Default::default(), Default::default()).unwrap(),
        apart,
        0.012,
    );
    let c = g.clearance(&s.a.home, &s.b.home, 0.5);
    assert_eq!(c.distance_m, 0.5, "{c:?}");
}

#[test]
fn plan_design_covariance_is_the_cramer_rao_bound() {
    let s = scene(&PURE_NOISE);
    let (a, b) = models(&s);
    let d = designed(&s, &a, &b, 8, 300);
    let qs = clasp_q(&d);
    let p = predict(&a, &b, &s.plan_settings(), &qs).expect("8 clasps determine the base");
    let x = s.nominal_base_a_from_base_b;
    let pairs: Vec<ClaspPair> = qs
        .iter()
        .enumerate()
        .map(|(i, (qa, qb))| {
            ClaspPair::new(
                format!("{i}"),
                Point3::from(a.chain.base_from_tip(qa).translation.vector),
                Point3::from(b.chain.base_from_tip(qb).translation.vector),
            )
        })
        .collect();
    let crb = cramer_rao(&pairs, &x, 0.02e-3);
    let rel = (p.noise - crb).norm() / crb.norm();
    assert!(rel < 1e-6, "design covariance differs from the CRB by {rel:e}");
    assert_eq!(p.model_error.norm(), 0.0);
    assert_eq!(p.clasp_offset.norm(), 0.0);
}

#[test]
fn plan_predicted_bound_matches_monte_carlo() {
    // 400 noisy calibrations of one designed clasp set: the RMS translation and rotation
    // errors against the predicted root sums of squares. The RMS of 400 draws of a 3-dof
    // error has a relative spread of about 1/sqrt(2 * 400) = 3.5%; the refined (Huber)
    // estimator loses about 5% of variance to least squares on Gaussian noise: 12% allowed.
    let s = scene(&PURE_NOISE);
    let (a, b) = models(&s);
    let d = designed(&s, &a, &b, 12, 300);
    let qs = clasp_q(&d);
    let sigma = predict(&a, &b, &s.plan_settings(), &qs).unwrap().noise_1sigma();
    let truth = s.nominal_base_a_from_base_b;
    let mut r = rng(41);
    let (mut t2, mut r2) = (0.0, 0.0);
    let n = 400;
    for _ in 0..n {
        let pairs: Vec<ClaspPair> = qs
            .iter()
            .enumerate()
            .map(|(i, (qa, qb))| {
                let pa = Point3::from(a.chain.base_from_tip(qa).translation.vector) + gauss3(&mut r) * 0.02e-3;
                ClaspPair::new(format!("{i}"), pa, Point3::from(b.chain.base_from_tip(qb).translation.vector))
            })
            .collect();
        let c = calibrate(&pairs, &CalibOptions::with_method(Method::Refined)).unwrap();
        let (rot, trans) = handclasp::calib::forms::transform_error(&c.base_a_from_base_b, &truth);
        t2 += (trans * 1e3).powi(2);
        r2 += rot.to_degrees().powi(2);
    }
    let (t_rms, r_rms) = ((t2 / n as f64).sqrt(), (r2 / n as f64).sqrt());
    let tr = t_rms / sigma.translation_rss_mm;
    let rr = r_rms / sigma.rotation_rss_deg;
    assert!(
        (tr - 1.0).abs() < 0.12,
        "translation RMS {t_rms} mm against predicted {} ({tr})",
        sigma.translation_rss_mm
    );
    assert!((rr - 1.0).abs() < 0.12, "rotation RMS {r_rms} deg against predicted {} ({rr})", sigma.rotation_rss_deg);
}

#[test]
fn plan_exchange_finds_the_exhaustive_optimum() {
    // 4 of 10 random rows (210 subsets), every criterion: the greedy + exchange choice (a
    // heuristic: single swaps can stall) is within 1% of the best subset's criterion (of its
    // determinant for d)
    let mut r = rng(7);
    let rows: Vec<Rows> = (0..10)
        .map(|_| {
            let j = DMatrix::from_fn(3, 6, |_, _| gauss3(&mut r).x);
            let ju = DMatrix::from_fn(3, 2, |_, _| gauss3(&mut r).y * 0.3);
            let jc = DMatrix::from_fn(3, 3, |_, _| gauss3(&mut r).z * 0.1);
            Rows { j, ju, jc, noise: Matrix3::identity() * 0.5 }
        })
        .collect();
    for c in Criterion::ALL {
        let empty = Sums::new(6, 2);
        let chosen = select(&rows, &empty, 4, c, &|_, _| true);
        let score = |set: &[usize]| {
            let mut s = Sums::new(6, 2);
            for &k in set {
                s.add(&rows[k]);
            }
            s.score(c, 0.0)
        };
        let mut best = f64::INFINITY;
        for i in 0..10 {
            for j in i + 1..10 {
                for k in j + 1..10 {
                    for l in k + 1..10 {
                        best = best.min(score(&[i, j, k, l]));
                    }
                }
            }
        }
        let got = score(&chosen);
        let gap = if c == Criterion::D { (got - best).exp() - 1.0 } else { (got - best) / best.abs() };
        assert!((-1e-12..0.01).contains(&gap), "{c}: chose {chosen:?} scoring {got}, the best is {best} ({gap})");
    }
}

#[test]
fn plan_beats_random_clasps_on_its_criterion() {
    let s = scene(&[]);
    let (a, b) = models(&s);
    let mut settings = DesignSettings::from_settings(&s.plan_settings(), Criterion::A, 12);
    settings.candidates = 600;
    let d = design_clasps(&a, &b, &s.plan_settings(), &settings, &[], &mut |_, _| {}).unwrap();
    let random = handclasp::plan::plan_all(&a, &b, &s.plan_settings()).unwrap();
    let rq: Vec<_> = random.iter().map(|p| (p.q_a.clone(), p.q_b_clasp().to_vec())).collect();
    let planned = d.prediction.total_1sigma().translation_rss_mm;
    let random = predict(&a, &b, &s.plan_settings(), &rq).unwrap().total_1sigma().translation_rss_mm;
    assert!(planned < random, "planned {planned} mm, random {random} mm");
}

#[test]
fn plan_scene_errors_name_the_field() {
    let o = vec![("clasps.plan".to_string(), "\"bogus\"".to_string())];
    let e = load_scene(Path::new("scenes/default.toml"), &o).unwrap_err().to_string();
    assert!(e.contains("clasps.plan") && e.contains("bogus") && e.contains("d-optimal"), "{e}");
    // a box no arm reaches: the error says how many candidates were found
    let s = scene(&[("clasps.box_min_m", "[3.0, 3.0, 3.0]"), ("clasps.box_max_m", "[3.1, 3.1, 3.1]")]);
    let (a, b) = models(&s);
    let mut settings = DesignSettings::from_settings(&s.plan_settings(), Criterion::D, 12);
    settings.candidates = 50;
    let e = design_clasps(&a, &b, &s.plan_settings(), &settings, &[], &mut |_, _| {}).unwrap_err();
    // the planner names the field; the scene locates it in its file
    assert!(matches!(&e, handclasp::plan::PlanError::Setting(f) if f.field == "clasps.count"), "{e}");
    let e = s.plan_error(e).to_string();
    assert!(e.starts_with("scenes/default.toml:") && e.contains(": clasps.count: "), "{e}");
    assert!(e.contains("only 0 of 50") && e.contains("50 unreachable"), "{e}");
}

#[test]
fn plan_command_writes_a_plan_an_operator_can_teach_from() {
    let dir = std::env::temp_dir().join(format!("handclasp_plan_{}", std::process::id()));
    let csv = dir.join("plan.csv");
    let json = dir.join("plan.json");
    let out = handclasp(&[
        "plan",
        "scenes/default.toml",
        "--candidates",
        "400",
        "--count",
        "6",
        "--criterion",
        "a",
        "--out",
        csv.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("predicted 1-sigma") && stdout.contains("clasp noise (CRB)"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7, "{text}");
    assert!(
        lines[0].starts_with("clasp,a.shoulder_pan_joint,") && lines[0].ends_with(",b.joint_a6,x_m,y_m,z_m"),
        "{}",
        lines[0]
    );
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["clasps"].as_array().unwrap().len(), 6);
    assert!(doc["predicted_1sigma"]["translation_rss_mm"].as_f64().unwrap() > 0.0);

    // the next clasps after these six, as readings
    let readings = dir.join("made.csv");
    let header: Vec<&str> = lines[0].split(',').take(13).collect();
    let mut made = header.join(",") + "\n";
    for l in &lines[1..] {
        made += &(l.split(',').take(13).collect::<Vec<_>>().join(",") + "\n");
    }
    std::fs::write(&readings, made).unwrap();
    let next = dir.join("next.csv");
    let out = handclasp(&[
        "plan",
        "scenes/default.toml",
        "--candidates",
        "400",
        "--count",
        "3",
        "--after",
        readings.to_str().unwrap(),
        "--out",
        next.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("clasps already made: 6") && stdout.contains("with 9 clasps"), "{stdout}");
    let ids: Vec<String> = std::fs::read_to_string(&next)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    assert_eq!(ids, ["7", "8", "9"]);

    // a target the prior's model error forbids: not met, exit 1; a loose one: met
    let out = handclasp(&[
        "plan",
        "scenes/default.toml",
        "--candidates",
        "400",
        "--until",
        "0.01,0.001",
        "--out",
        next.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(String::from_utf8_lossy(&out.stdout).contains("not met"));
    let out = handclasp(&[
        "plan",
        "scenes/default.toml",
        "--candidates",
        "400",
        "--until",
        "2.0,0.2",
        "--out",
        next.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.contains("met with"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plan_for_an_identification_estimates_what_its_clasps_determine() {
    // offsets and lengths beside the base: the design's parameters are those the
    // identification itself keeps at the planned clasps (none it would hold as dependent);
    // 20 clasps 3 cm apart in the default cell's box
    let s = scene(&[("clasps.min_spread_m", "0.03")]);
    let (a, b) = models(&s);
    let mut settings = DesignSettings::from_settings(&s.plan_settings(), Criterion::D, 20);
    settings.candidates = 400;
    settings.identify = handclasp::calib::ParamSet { zero_offsets: true, link_lengths: true, compliance: false };
    settings.prior = None;
    let d = design_clasps(&a, &b, &s.plan_settings(), &settings, &[], &mut |_, _| {}).unwrap();
    assert!(d.estimated.len() >= 8, "{:?}", d.estimated);
    let clasps: Vec<handclasp::calib::JointClasp> = d
        .plans
        .iter()
        .map(|p| handclasp::calib::JointClasp {
            id: p.id.clone(),
            q_a: p.q_a.clone(),
            q_b: p.q_b_clasp().to_vec(),
            torques: None,
        })
        .collect();
    let options = handclasp::calib::IdentifyOptions { params: settings.identify, ..Default::default() };
    let id = handclasp::calib::identify(&clasps, &a.chain, &b.chain, &options).unwrap();
    for name in &d.estimated {
        assert!(
            !id.unidentifiable.iter().any(|u| &u.parameter == name),
            "{name} is planned as estimated but the identification holds it"
        );
    }
}
