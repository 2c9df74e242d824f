//! Nothing silently wrong: every case here once gave an answer, a panic or a wrong blame where
//! it must give a refusal with the right exit code and a message naming the cause.

use std::path::{Path, PathBuf};

use handclasp::calib::{CalibError, CalibOptions, ClaspPair, Degeneracy, Method, calibrate};
use handclasp::scene::load_scene;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::cli_calibrate::{handclasp, scratch};
use crate::cli_readings::ROBOT_FLAGS;
use crate::common::*;
use crate::scene_files::edited;

fn truth() -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(1.2, 0.15, 0.02), UnitQuaternion::from_euler_angles(-0.01, 0.03, 2.6))
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn line_of(path: &Path, needle: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().position(|l| l.trim_start().starts_with(needle)).unwrap() + 1
}

// ---- 1. refuse what cannot be trusted ------------------------------------------------------

/// Points on a line (0.6 m long), `n` of them, each side with Gaussian noise `sigma`.
fn noisy_line(n: usize, sigma: f64, seed: u64) -> Vec<ClaspPair> {
    let dir = Vector3::new(0.6, -0.2, 0.3).normalize();
    let pts: Vec<_> =
        (0..n).map(|k| Point3::new(0.45, 0.0, 0.35) + dir * (0.6 * k as f64 / (n - 1) as f64 - 0.3)).collect();
    noisy(&exact_pairs(&truth(), &pts), sigma, &mut rng(seed))
}

#[test]
fn noisy_collinear_sets_are_refused_at_every_noise_level_and_seed() {
    // four collinear clasps with 50 um of noise once calibrated with exit 0, 147 degrees off;
    // other counts and noise levels too: 20 seeds each, every method, every one refused
    for (n, sigma) in [(4, 50e-6), (4, 5e-6), (6, 50e-6), (12, 0.5e-3), (8, 1e-6)] {
        for seed in 0..20 {
            let pairs = noisy_line(n, sigma, seed);
            for m in Method::ALL {
                match calibrate(&pairs, &CalibOptions::with_method(m)) {
                    Err(CalibError::Undetermined { kind: Degeneracy::Collinear, .. })
                    | Err(CalibError::Degenerate { .. })
                    | Err(CalibError::Undetermined { kind: Degeneracy::Coplanar, .. }) => {}
                    other => panic!(
                        "n {n}, sigma {sigma}, seed {seed}, {m}: {:?}",
                        other.map(|c| (c.base_a_from_base_b, c.conditioning, c.uncertainty.sigma_point_m))
                    ),
                }
            }
        }
    }
}

#[test]
fn noisy_coplanar_sets_are_refused_by_gan_dai_and_solved_by_the_others() {
    // a plane with 50 um of noise: eq. 13 needs volume; the other methods need only a plane
    for seed in 0..20 {
        let mut r = rng(100 + seed);
        let pts: Vec<_> = workspace_points(&mut r, 10, 0.6).iter().map(|p| Point3::new(p.x, p.y, 0.3)).collect();
        let pairs = noisy(&exact_pairs(&truth(), &pts), 50e-6, &mut r);
        match calibrate(&pairs, &CalibOptions::with_method(Method::GanDai)) {
            Err(CalibError::Undetermined { kind: Degeneracy::Coplanar, spread_m, noise_m, .. }) => {
                assert!(spread_m <= handclasp::calib::SPREAD_OVER_NOISE * noise_m);
            }
            other => panic!("seed {seed}: {:?}", other.map(|c| c.base_a_from_base_b)),
        }
        let cal = calibrate(&pairs, &CalibOptions::with_method(Method::Refined)).unwrap();
        let (rot, trans) = handclasp::calib::forms::transform_error(&cal.base_a_from_base_b, &truth());
        assert!(rot < 0.05 && trans < 1e-3, "seed {seed}: {rot} deg, {trans} m");
    }
}

#[test]
fn well_spread_sets_still_calibrate() {
    // the refusal must not catch real sets: a 0.6 m box with 50 um noise, 4 to 12 clasps
    for n in [4, 6, 12] {
        for seed in 0..20 {
            let mut r = rng(200 + seed);
            let pairs = noisy(&exact_pairs(&truth(), &workspace_points(&mut r, n, 0.6)), 50e-6, &mut r);
            for m in Method::ALL {
                assert!(calibrate(&pairs, &CalibOptions::with_method(m)).is_ok(), "n {n}, seed {seed}, {m}");
            }
        }
    }
}

#[test]
fn three_clasps_are_too_few_for_every_method() {
    let pts = [Point3::new(0.4, 0.1, 0.2), Point3::new(0.6, -0.2, 0.3), Point3::new(0.5, 0.3, 0.6)];
    let pairs = exact_pairs(&truth(), &pts);
    for m in Method::ALL {
        match calibrate(&pairs, &CalibOptions::with_method(m)) {
            Err(CalibError::TooFewClasps { needed: 4, got: 3, .. }) => {}
            other => panic!("{m}: {:?}", other.map(|c| c.conditioning)),
        }
    }
    let dir = scratch("three-rows");
    let text = std::fs::read_to_string("tests/data/example_points.csv").unwrap();
    let three: String = text.lines().take(4).map(|l| format!("{l}\n")).collect();
    let p = write(&dir, "three.csv", &three);
    let out = handclasp(&["calibrate", "--points", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("at least 4 clasps, got 3"), "{}", stderr(&out));
}

#[test]
fn coordinates_beyond_any_reach_are_refused_not_called_collinear() {
    let mut r = rng(8);
    let mut pairs = exact_pairs(&truth(), &workspace_points(&mut r, 6, 0.6));
    pairs[2].p_in_a.y = 1e308;
    match calibrate(&pairs, &CalibOptions::default()) {
        Err(e @ CalibError::OutOfReach { .. }) => {
            let m = e.to_string();
            assert!(m.contains("clasp `3`") && m.contains("a_y_m") && m.contains("millimetres"), "{m}");
        }
        other => panic!("{:?}", other.map(|c| c.conditioning)),
    }
    // points written in millimetres: the same refusal
    let mm: Vec<ClaspPair> = exact_pairs(&truth(), &workspace_points(&mut r, 6, 0.6))
        .into_iter()
        .map(|p| ClaspPair { p_in_a: p.p_in_a * 1000.0, p_in_b: p.p_in_b * 1000.0, ..p })
        .collect();
    assert!(matches!(calibrate(&mm, &CalibOptions::default()), Err(CalibError::OutOfReach { .. })));
}

/// The example readings with every joint value turned into degrees.
fn readings_in_degrees(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string("tests/data/example_readings.csv").unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 || line.starts_with('#') {
            out += line;
        } else {
            let f: Vec<String> = line
                .split(',')
                .enumerate()
                .map(
                    |(k, v)| if k == 0 { v.to_string() } else { format!("{}", v.parse::<f64>().unwrap().to_degrees()) },
                )
                .collect();
            out += &f.join(",");
        }
        out.push('\n');
    }
    write(dir, "degrees.csv", &out)
}

#[test]
fn readings_in_degrees_are_refused_with_the_diagnosis_and_read_with_units_deg() {
    let dir = scratch("degrees");
    let deg = readings_in_degrees(&dir);
    for method in ["refined", "svd", "gan-dai"] {
        let mut args = vec!["calibrate", "--readings", deg.to_str().unwrap(), "--method", method];
        args.extend_from_slice(&ROBOT_FLAGS);
        let out = handclasp(&args);
        let e = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{method}: {e}");
        assert!(e.contains("rms residual") && e.contains("in degrees") && e.contains("--units deg"), "{method}: {e}");
    }
    // read as degrees, the same calibration as the radians file to 1e-9
    let json = |path: &Path, units: &str, name: &str| {
        let j = dir.join(name);
        let mut args =
            vec!["calibrate", "--readings", path.to_str().unwrap(), "--units", units, "--json", j.to_str().unwrap()];
        args.extend_from_slice(&ROBOT_FLAGS);
        let out = handclasp(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(j).unwrap()).unwrap();
        let t: Vec<f64> =
            v["base_a_from_base_b"]["translation_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        t
    };
    let a = json(Path::new("tests/data/example_readings.csv"), "rad", "rad.json");
    let b = json(&deg, "deg", "deg.json");
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 1e-9, "{a:?} vs {b:?}");
    }
}

#[test]
fn a_reversed_joint_order_is_diagnosed() {
    let dir = scratch("reversed");
    let text = std::fs::read_to_string("tests/data/example_readings.csv").unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // robot A's six columns named in the opposite order (the values stay where they are)
    let mut h: Vec<String> = header.iter().map(|s| s.to_string()).collect();
    h[1..7].reverse();
    let mut out = h.join(",") + "\n";
    for l in lines {
        out += l;
        out.push('\n');
    }
    let p = write(&dir, "reversed.csv", &out);
    let mut args = vec!["calibrate", "--readings", p.to_str().unwrap(), "--method", "svd"];
    args.extend_from_slice(&ROBOT_FLAGS);
    let o = handclasp(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("robot A's joint columns look reversed"), "{}", stderr(&o));
}

// ---- 2. atomic outputs and readers that refuse a cut file ---------------------------------

#[test]
fn a_readings_file_cut_short_is_refused_naming_its_last_line() {
    let dir = scratch("cut");
    let text = std::fs::read_to_string("tests/data/example_readings.csv").unwrap();
    // as a full disk leaves it: inside a number of clasp 9's row
    let at = text.lines().take(9).map(|l| l.len() + 1).sum::<usize>() + 40;
    let p = write(&dir, "cut.csv", &text[..at]);
    let mut args = vec!["calibrate", "--readings", p.to_str().unwrap()];
    args.extend_from_slice(&ROBOT_FLAGS);
    let out = handclasp(&args);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains(":10: the file does not end with a newline"), "{}", stderr(&out));
}

#[test]
fn a_set_that_cannot_be_written_leaves_the_earlier_set_intact() {
    let dir = scratch("set");
    handclasp::output::write_set(&dir, &[("readings.csv", b"old readings\n"), ("result.json", b"{\"old\": 1}\n")])
        .unwrap();
    // the second file of the new set cannot be written (a folder where its temporary file goes)
    let blocker = dir.join(format!(".tmp-{}-result.json", std::process::id()));
    std::fs::create_dir_all(&blocker).unwrap();
    let e = handclasp::output::write_set(&dir, &[("readings.csv", b"new\n"), ("result.json", b"{}\n")]).unwrap_err();
    assert!(e.to_string().contains("left as they were"), "{e}");
    assert_eq!(std::fs::read_to_string(dir.join("readings.csv")).unwrap(), "old readings\n");
    assert_eq!(std::fs::read_to_string(dir.join("result.json")).unwrap(), "{\"old\": 1}\n");
    // no temporary file is left behind
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp-") && e.path() != blocker)
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // a folder in a file's place is refused before anything is replaced
    std::fs::remove_dir(&blocker).unwrap();
    std::fs::create_dir_all(dir.join("truth.csv")).unwrap();
    let e = handclasp::output::write_set(&dir, &[("readings.csv", b"new\n"), ("truth.csv", b"t\n")]).unwrap_err();
    assert!(e.to_string().contains("a folder is in its place"), "{e}");
    assert_eq!(std::fs::read_to_string(dir.join("readings.csv")).unwrap(), "old readings\n");
    handclasp::output::write_set(&dir, &[("readings.csv", b"new\n")]).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("readings.csv")).unwrap(), "new\n");
}

// ---- 5. exit codes by kind: a full stdout ---------------------------------------------------

#[test]
fn a_full_stdout_is_exit_2_with_one_line_not_a_panic() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else { return };
    for args in [
        vec!["calibrate", "--points", "tests/data/example_points.csv"],
        vec!["calibrate", "--points", "tests/data/example_points.csv", "--method", "gan-dai"],
        vec!["fk", "--urdf", "robots/ur5e.urdf", "--q", "0,-1.57,1.57,0,1.57,0"],
        vec!["--help"],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_handclasp"))
            .args(&args)
            .stdout(full.try_clone().unwrap())
            .output()
            .unwrap();
        let e = stderr(&out);
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
    }
}

// ---- 4. bounds, caps and URDFs the testbed cannot simulate ----------------------------------

#[test]
fn counts_and_steps_out_of_range_are_refused_at_once_naming_the_field() {
    let start = std::time::Instant::now();
    for (set, field) in [
        ("clasps.count=100000000", "clasps.count:"),
        ("physics.dt_s=1e-9", "physics.dt_s:"),
        ("controller.grip_force_n=1e9", "controller.grip_force_n:"),
        ("approach.approach_error_mm=1000", "approach.approach_error_mm:"),
    ] {
        let out = handclasp(&["run", "scenes/default.toml", "--set", set, "--out", "/nonexistent/never"]);
        let e = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{set}: {e}");
        assert!(e.contains(field) && e.contains("override"), "{set}: {e}");
    }
    let out = handclasp(&["plan", "scenes/default.toml", "--candidates", "100000000", "--out", "/nonexistent/p.csv"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--candidates 100000000"), "{}", stderr(&out));
    for extra in
        [vec!["--trials", "1000000000"], vec!["--trials", "2", "--sweep", "physics.finger_friction=0.1:0.5:100000000"]]
    {
        let mut args = vec!["stress", "scenes/default.toml", "--out", "/nonexistent/s"];
        args.extend_from_slice(&extra);
        let out = handclasp(&args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("at most") || stderr(&out).contains("more than"), "{}", stderr(&out));
    }
    // each refusal is immediate, not after minutes of work
    assert!(start.elapsed().as_secs() < 60, "{:?}", start.elapsed());
}

/// A copy of `robots/` where `file` has `from` replaced by `to`, and the default scene using it.
fn robots_with(dir: &Path, file: &str, from: &str, to: &str) -> PathBuf {
    let robots = dir.join("robots");
    std::fs::create_dir_all(&robots).unwrap();
    for f in ["ur5e.urdf", "kr6r900sixx.urdf", "probe.urdf", "gripper.urdf"] {
        let text = std::fs::read_to_string(Path::new("robots").join(f)).unwrap();
        let text = if f == file {
            assert!(text.contains(from), "`{from}` is not in {f}");
            text.replacen(from, to, 1)
        } else {
            text
        };
        std::fs::write(robots.join(f), text).unwrap();
    }
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let p = scenes.join("s.toml");
    std::fs::copy("scenes/default.toml", &p).unwrap();
    p
}

#[test]
fn urdfs_the_testbed_cannot_simulate_are_bad_input_naming_the_link_or_joint() {
    let dir = scratch("urdfs");
    // a moving link without mass
    let s = robots_with(&dir.join("mass"), "ur5e.urdf", "<mass value=\"1.37\"/>", "<mass value=\"0\"/>");
    let out = handclasp(&["run", s.to_str().unwrap(), "--out", dir.join("o1").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("wrist_1_link") && stderr(&out).contains("mass"), "{}", stderr(&out));
    // a revolute joint without <limit>
    let text = std::fs::read_to_string("robots/kr6r900sixx.urdf").unwrap();
    let a4 = text.find("name=\"joint_a4\"").unwrap();
    let lim = a4 + text[a4..].find("<limit").unwrap();
    let end = lim + text[lim..].find("/>").unwrap() + 2;
    let s = robots_with(&dir.join("limit"), "kr6r900sixx.urdf", &text[lim..end], "");
    let out = handclasp(&["run", s.to_str().unwrap(), "--out", dir.join("o2").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("joint_a4") && stderr(&out).contains("<limit"), "{}", stderr(&out));
    assert!(!stderr(&out).contains("clasps.count"), "{}", stderr(&out));
}

#[test]
fn a_home_pose_outside_the_limits_or_of_the_wrong_length_names_home_rad() {
    let text = std::fs::read_to_string("scenes/default.toml").unwrap();
    let home = text.lines().find(|l| l.starts_with("home_rad")).unwrap().to_string();
    let p = edited("five.toml", &home, "home_rad = [0.0, -1.57, 1.57, 0.0, 1.57]");
    let e = load_scene(&p, &[]).unwrap_err().to_string();
    let line = line_of(&p, "home_rad = [0.0, -1.57, 1.57, 0.0, 1.57]");
    assert!(e.starts_with(&format!("{}:{line}: robots.a.home_rad:", p.display())) && e.contains("5 values"), "{e}");
    let p = edited("far.toml", &home, "home_rad = [0.0, -1.57, 1.57, 0.0, 1.57, 9.0]");
    let e = load_scene(&p, &[]).unwrap_err().to_string();
    assert!(e.contains("robots.a.home_rad[5]:") && e.contains("outside joint"), "{e}");
}

// ---- 6. blame the right line ----------------------------------------------------------------

#[test]
fn wrong_blames_name_the_field_and_the_line_the_user_wrote() {
    // an override's bad value says it came from the override
    let e = load_scene(Path::new("scenes/default.toml"), &[("physics.finger_friction".into(), "-1.0".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("physics.finger_friction:") && e.contains("override `physics.finger_friction=-1.0`"), "{e}");
    // a bare string is refused with the hint to quote it
    let e = load_scene(Path::new("scenes/default.toml"), &[("clasps.plan".into(), "d-optimal".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("quoted") && e.contains("clasps.plan=\"d-optimal\""), "{e}");
    // a URDF path that is a folder
    let robots = std::fs::canonicalize("robots").unwrap();
    let p = edited("folder.toml", "\"../robots/ur5e.urdf\"", &format!("\"{}\"", robots.display()));
    let e = load_scene(&p, &[]).unwrap_err().to_string();
    assert!(e.contains("robots.a.arm:") && e.contains("is a folder"), "{e}");
    // a swept integer key: whole values set it, a fraction is refused
    let s = load_scene(Path::new("scenes/default.toml"), &[("clasps.count".into(), "6.0".into())]).unwrap();
    assert!(matches!(s.clasps, handclasp::scene::ClaspTargets::Generated { count: 6, .. }));
    let e =
        load_scene(Path::new("scenes/default.toml"), &[("clasps.count".into(), "6.5".into())]).unwrap_err().to_string();
    assert!(e.contains("clasps.count:") && e.contains("not a whole number"), "{e}");
    // a bad --shard names the flag
    let out =
        handclasp(&["stress", "scenes/default.toml", "--trials", "2", "--shard", "x/2", "--out", "/nonexistent/s"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--shard x/2"), "{}", stderr(&out));
}

// ---- 7. the seat check follows the tools' geometry -------------------------------------------

#[test]
fn the_seated_stroke_follows_the_probe_and_gripper_geometry() {
    use handclasp::kinematics::{ChainSpec, RobotModel};
    let load = |arm: &str, tool: &Path| RobotModel::load(Path::new(arm), Some(tool), &ChainSpec::default()).unwrap();
    let a = load("robots/ur5e.urdf", Path::new("robots/probe.urdf"));
    let b = load("robots/kr6r900sixx.urdf", Path::new("robots/gripper.urdf"));
    let s = handclasp::plan::seated_stroke_m(&a, &b, &Default::default()).unwrap();
    // the gripper's comment: at 0.025 m the grooves touch the centred 30 mm ball
    assert!((s - 0.025).abs() < 1e-6, "{s}");
    // a 36 mm ball seats shallower: the 45 degree walls stand sqrt 2 times the radius change back
    let dir = scratch("probe");
    let text = std::fs::read_to_string("robots/probe.urdf").unwrap().replace("radius=\"0.015\"", "radius=\"0.018\"");
    let large = write(&dir, "probe_36.urdf", &text);
    let s36 = handclasp::plan::seated_stroke_m(&load("robots/ur5e.urdf", &large), &b, &Default::default()).unwrap();
    assert!((s36 - (0.025 - 0.003 * std::f64::consts::SQRT_2)).abs() < 1e-6, "{s36}");
    // a 24 mm ball would seat 4.2 mm deeper, but finger 2's mouth-side wall meets the probe's
    // stem first (at 28.1 mm, where the simulated fingers stop too): it cannot be seated, and a
    // run once read such clasps as "0 failed", 4.1 mm off
    let text = std::fs::read_to_string("robots/probe.urdf").unwrap().replace("radius=\"0.015\"", "radius=\"0.012\"");
    let small = write(&dir, "probe_24.urdf", &text);
    let e = handclasp::plan::seated_stroke_m(&load("robots/ur5e.urdf", &small), &b, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("finger_2") && e.contains("stem") && e.contains("cannot seat"), "{e}");
    // a 4 mm ball the grooves cannot hold (at 6 mm the fingers would meet it at their limit)
    let text = std::fs::read_to_string("robots/probe.urdf").unwrap().replace("radius=\"0.015\"", "radius=\"0.002\"");
    let tiny = write(&dir, "probe_4.urdf", &text);
    let e = handclasp::plan::seated_stroke_m(&load("robots/ur5e.urdf", &tiny), &b, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("too small"), "{e}");
    // a scene that states another stroke than the geometry is refused, naming the key
    let p = edited("stroke.toml", "seated_stroke_m = 0.025", "seated_stroke_m = 0.03");
    let out = handclasp(&["run", p.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let line = line_of(&p, "seated_stroke_m = 0.03");
    assert!(stderr(&out).contains(&format!(":{line}: controller.seated_stroke_m:")), "{}", stderr(&out));
    // and so does `validate`, whose experiments take the testbed's typed settings: the CLI
    // places the field the testbed names on the file's line
    let out = handclasp(&["validate", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains(&format!(":{line}: controller.seated_stroke_m:")), "{}", stderr(&out));
}

#[test]
fn an_unclosed_array_is_reported_at_its_own_line() {
    let text = std::fs::read_to_string("scenes/default.toml").unwrap();
    let home = text.lines().find(|l| l.starts_with("home_rad")).unwrap().to_string();
    let open = home.trim_end_matches(']').to_string();
    let p = edited("open.toml", &home, &open);
    let e = load_scene(&p, &[]).unwrap_err().to_string();
    let line = line_of(&p, &open);
    assert!(e.starts_with(&format!("{}:{line}: robots.a.home_rad:", p.display())), "line {line}: {e}");
}

#[test]
fn a_diverged_validate_experiment_is_exit_3_naming_the_row_and_the_time() {
    // at finger friction 5 (mu 1.5 with the probe) the block rig leaves physics in 1.5 s: its
    // numbers were once reported as measurements (a drift of 25 m/s), exit 1
    let out = handclasp(&["validate", "--set", "physics.finger_friction=5.0"]);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "{e}");
    assert!(e.contains("block-slip-onset: the simulation diverged (at t = "), "{e}");
    assert!(String::from_utf8_lossy(&out.stdout).is_empty(), "no table of non-measurements");
}
