//! Scene files and their overrides: errors name the line the user wrote, with or without
//! `--set` of other keys, and any u64 seed (a stress trial's) is a valid override.

use std::path::{Path, PathBuf};

use handclasp::scene::load_scene;

/// The default scene with `from` replaced by `to`, written where its robot paths still resolve.
pub fn edited(name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string("scenes/default.toml").unwrap();
    assert!(text.contains(from), "`{from}` is not in the default scene");
    let robots = std::fs::canonicalize("robots").unwrap();
    let text = text.replace(from, to).replace("\"../robots/", &format!("\"{}/", robots.display()));
    let dir = std::env::temp_dir().join(format!("handclasp_scene_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn line_of(path: &Path, needle: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().position(|l| l.starts_with(needle)).unwrap() + 1
}

fn set(kv: &[(&str, &str)]) -> Vec<(String, String)> {
    kv.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

#[test]
fn a_bad_value_is_reported_at_its_line_with_or_without_overrides() {
    for (name, from, to, field) in [
        ("friction.toml", "finger_friction = 0.5", "finger_friction = -0.5", "physics.finger_friction"),
        ("grip.toml", "grip_force_n = 8.0", "grip_force_n = -8.0", "controller.grip_force_n"),
        ("plan.toml", "plan = \"random\"", "plan = \"best\"", "clasps.plan"),
        ("type.toml", "finger_friction = 0.5", "finger_friction = \"high\"", "physics.finger_friction"),
        ("pgs.toml", "pgs_iterations = 8", "pgs_iterations = 0", "physics.pgs_iterations"),
        ("seat.toml", "seated_stroke_m = 0.025", "seated_stroke_m = -0.025", "controller.seated_stroke_m"),
        (
            "stab.toml",
            "stabilization_iterations = 0",
            "stabilization_iterations = 9",
            "physics.stabilization_iterations",
        ),
        ("recycle.toml", "contact_recycle_mm = 0.1", "contact_recycle_mm = 2.0", "physics.contact_recycle_mm"),
        (
            "projection.toml",
            "friction_projection = \"coulomb\"",
            "friction_projection = \"newton\"",
            "physics.friction_projection",
        ),
    ] {
        let p = edited(name, from, to);
        let line = line_of(&p, to);
        let want = format!("{}:{line}: {field}:", p.display());
        for overrides in [set(&[]), set(&[("clasps.count", "6")]), set(&[("clasps.count", "6"), ("seed", "7")])] {
            let e = load_scene(&p, &overrides).unwrap_err().to_string();
            assert!(e.starts_with(&want), "{overrides:?}: `{e}`, want `{want}`");
        }
    }
}

#[test]
fn any_u64_seed_overrides_the_scene() {
    let s = load_scene(Path::new("scenes/default.toml"), &set(&[("seed", "9674411435783283758")])).unwrap();
    assert_eq!(s.seed, 9_674_411_435_783_283_758);
    let s = load_scene(Path::new("scenes/default.toml"), &set(&[("seed", "18446744073709551615")])).unwrap();
    assert_eq!(s.seed, u64::MAX);
    // the seed draws the nominal guess: two seeds, two guesses; the same seed, the same guess
    let again = load_scene(Path::new("scenes/default.toml"), &set(&[("seed", "18446744073709551615")])).unwrap();
    assert_eq!(s.nominal_base_a_from_base_b, again.nominal_base_a_from_base_b);
    let other = load_scene(Path::new("scenes/default.toml"), &set(&[("seed", "1")])).unwrap();
    assert_ne!(s.nominal_base_a_from_base_b, other.nominal_base_a_from_base_b);
    let e = load_scene(Path::new("scenes/default.toml"), &set(&[("seed", "-3")])).unwrap_err().to_string();
    assert!(e.contains(":5: seed:") && e.contains("not a seed"), "{e}");
}

#[test]
fn the_stress_table_is_checked_with_the_scene() {
    let p = edited("stress.toml", "held_out_points = 40\n", "held_out_points = 40\n\n[stress]\ntrails = 3\n");
    let line = line_of(&p, "trails = 3");
    let e = load_scene(&p, &[]).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:{line}:", p.display())) && e.contains("trails"), "{e}");
}

#[test]
fn a_load_in_the_clasp_frame_is_sized_by_the_clasp_capacity_and_checked() {
    // 0.5 of the predicted capacity along +z at the default grip (8 N) and friction
    // (0.5 x 0.3): 0.5 x 12.52 N, in the clasp frame
    let from = "direction_world = [0.0, 0.0, -1.0]";
    let p = edited("capacity.toml", from, "direction_gripper = [0.0, 0.0, 1.0]");
    let s = load_scene(&p, &set(&[("disturbance.force_n", "0.0")])).unwrap();
    assert_eq!(s.disturbance.frame, handclasp::scene::LoadFrame::Gripper);
    assert_eq!(s.disturbance.force_n, nalgebra::Vector3::zeros());
    let text = std::fs::read_to_string(&p).unwrap().replace("force_n = 0.0", "capacity_fraction = 0.5");
    std::fs::write(&p, text).unwrap();
    let s = load_scene(&p, &[]).unwrap();
    let capacity = handclasp::gripper::clasp_capacity_n(8.0, 0.15)[2];
    assert!((s.disturbance.force_n.z - 0.5 * capacity).abs() < 1e-12, "{:?}", s.disturbance.force_n);
    // refused: a fraction along no single axis, both directions, a hold without a ramp
    for (key, value, field) in [
        ("disturbance.direction_gripper", "[1.0, 0.0, 1.0]", "disturbance.capacity_fraction"),
        ("disturbance.hold_s", "2.0", "disturbance.hold_s"),
    ] {
        let e = load_scene(&p, &set(&[(key, value)])).unwrap_err().to_string();
        assert!(e.contains(&format!("{field}:")), "{key}: {e}");
    }
    let both = edited("both.toml", from, &format!("{from}\ndirection_gripper = [0.0, 0.0, 1.0]"));
    let e = load_scene(&both, &[]).unwrap_err().to_string();
    assert!(e.contains("disturbance.direction_gripper:") && e.contains("not both"), "{e}");
}

/// A file written before the keys carried their units still loads, to the same settings, and
/// says so; `--set` finds a renamed key by either name, and an error at it names its line.
#[test]
fn a_key_under_its_former_name_still_loads_and_is_named() {
    let now = edited("now.toml", "name = ", "name = ");
    let text = std::fs::read_to_string(&now).unwrap();
    let mut old: Vec<String> = text.lines().map(str::to_string).collect();
    for (former, current) in handclasp::scene::RENAMED_KEYS {
        let (f, c) = (former.split_once('.').unwrap().1, current.split_once('.').unwrap().1);
        for l in old.iter_mut().filter(|l| l.starts_with(&format!("{c} ="))) {
            *l = l.replacen(c, f, 1);
        }
    }
    let old = old.join("\n") + "\n";
    assert_ne!(old, text, "the default scene uses no renamed key");
    let before = edited("before.toml", "name = ", "name = ");
    std::fs::write(&before, old).unwrap();
    let (a, b) = (load_scene(&now, &[]).unwrap(), load_scene(&before, &[]).unwrap());
    assert!(a.notes.is_empty(), "{:?}", a.notes);
    assert!(
        b.notes.iter().any(|n| n.contains("`controller.arm_stiffness` is now `controller.arm_stiffness_nm_per_rad`")),
        "{:?}",
        b.notes
    );
    assert_eq!(
        (a.controller.clone(), a.motion.clone(), a.sensors.clone()),
        (b.controller.clone(), b.motion.clone(), b.sensors.clone())
    );
    // --set by either name, on a file written with either name
    for p in [&now, &before] {
        for key in ["controller.arm_stiffness", "controller.arm_stiffness_nm_per_rad"] {
            let s = load_scene(p, &set(&[(key, "123456.0")])).unwrap();
            assert_eq!(s.controller.arm_stiffness_nm_per_rad, 123456.0, "{key} on {}", p.display());
        }
        // a bad value at a renamed key: its line as written, its current name, the override said
        let written = if p == &now { "arm_stiffness_nm_per_rad =" } else { "arm_stiffness =" };
        let line = line_of(p, written);
        let e = load_scene(p, &set(&[("controller.arm_stiffness", "-1.0")])).unwrap_err().to_string();
        let want = format!("{}:{line}: controller.arm_stiffness_nm_per_rad:", p.display());
        assert!(e.starts_with(&want) && e.contains("override `controller.arm_stiffness=-1.0`"), "`{e}`, want `{want}`");
    }
}

/// A third robot written into a two-robot scene is refused at its line, saying where it goes.
#[test]
fn a_third_robot_in_a_two_robot_scene_says_where_it_belongs() {
    let third = "[robots.c]\narm = \"../robots/ur5e.urdf\"\ntool = \"../robots/probe.urdf\"\nhome_rad = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n\n[robots.b]";
    let p = edited("third.toml", "[robots.b]", third);
    let line = line_of(&p, "[robots.c]");
    let e = load_scene(&p, &[]).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:{line}: robots.c: unknown field `c`", p.display())), "{e}");
    assert!(e.contains("`[bystanders.c]`") && e.contains("docs/cells.md"), "{e}");
}

/// The clasp's two waits (`motion.standoff_dwell_s`, `motion.release_open_s`) are the scene's:
/// longer ones lengthen exactly those phases, by the difference to a step (1/240 s) per clasp,
/// and a negative one is refused at its line.
#[test]
fn the_clasp_waits_are_settings_that_lengthen_their_phases() {
    use crate::cli_calibrate::{handclasp, scratch};
    let phases = |name: &str, extra: &[&str]| {
        let dir = scratch(name);
        let mut args = vec!["run", "scenes/default.toml", "--out", dir.to_str().unwrap(), "--set", "clasps.count=4"];
        args.extend_from_slice(extra);
        let out = handclasp(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let result: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
        let clasps = result["clasps_used"].as_f64().unwrap();
        let p = result["phase_time_s"].clone();
        move |k: &str| p[k].as_f64().unwrap() / clasps
    };
    let before = phases("waits_default", &[]);
    let after = phases("waits_long", &["--set", "motion.standoff_dwell_s=0.05", "--set", "motion.release_open_s=0.1"]);
    let step = 1.0 / 240.0;
    assert!((after("stand-off") - before("stand-off") - 0.05).abs() <= step, "stand-off");
    assert!((after("release") - before("release") - 0.05).abs() <= step, "release");
    assert!((before("approach") - after("approach")).abs() <= step, "approach");
    let p = edited("negative_wait.toml", "release_open_s = 0.05", "release_open_s = -0.05");
    let out = handclasp(&["run", p.to_str().unwrap(), "--out", scratch("waits_negative").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let line = line_of(&p, "release_open_s");
    assert!(err.contains(&format!(":{line}: motion.release_open_s")), "{err}");
}
