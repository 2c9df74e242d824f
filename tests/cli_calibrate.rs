//! `handclasp calibrate --points`: the report, the JSON, and exit code 2 on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::*;

pub fn handclasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_handclasp")).args(args).output().expect("spawn handclasp")
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("handclasp-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn example_file_calibrates_and_writes_the_json_fields() {
    let dir = scratch("json");
    let json = dir.join("r.json");
    let out = handclasp(&["calibrate", "--points", "tests/data/example_points.csv", "--json", json.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for needle in ["method: refined", "KUKA:", "ABB:", "static_transform_publisher", "Cramér–Rao", "condition number"]
    {
        assert!(stdout.contains(needle), "report lacks {needle}:\n{stdout}");
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["method", "clasps_used", "residuals_m", "rms_residual_m", "outliers", "condition_number"] {
        assert!(v.get(key).is_some(), "json lacks {key}");
    }
    let x = &v["base_a_from_base_b"];
    for key in ["matrix", "translation_m", "quaternion_wxyz", "rpy_rad"] {
        assert!(x.get(key).is_some(), "json lacks base_a_from_base_b.{key}");
    }
    assert_eq!(v["clasps_used"], 12);
    assert_eq!(v["residuals_m"].as_array().unwrap().len(), 12);
    assert_eq!(v["uncertainty"]["rotation_deg_1sigma"].as_array().unwrap().len(), 3);
    assert_eq!(v["uncertainty"]["translation_mm_1sigma"].as_array().unwrap().len(), 3);
    // The example was made with a known transform (tests/data/README.md): the estimate must be near it.
    let t: Vec<f64> = x["translation_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let want = [1.2, 0.15, 0.02];
    for k in 0..3 {
        assert!((t[k] - want[k]).abs() < 1e-3, "translation {t:?} vs {want:?}");
    }
}

#[test]
fn bad_input_exits_2_with_file_line_and_column() {
    let dir = scratch("bad");
    let head = "clasp,a_x_m,a_y_m,a_z_m,b_x_m,b_y_m,b_z_m\n";
    let cases = [
        (
            "nan.csv",
            format!("{head}1,0.1,0.2,0.3,0.1,0.2,0.3\n2,nan,0,0,0,0,0\n"),
            "nan.csv:3: column `a_x_m`: `nan` is not finite",
        ),
        (
            "text.csv",
            format!("{head}1,0.1,0.2,0.3,0.1,0.2,zero\n"),
            "text.csv:2: column `b_z_m`: `zero` is not a number",
        ),
        ("header.csv", "clasp,x,y,z\n1,2,3,4\n".to_string(), "header.csv:1: bad header"),
        ("short.csv", format!("{head}1,0.1,0.2\n"), "short.csv:2: 3 fields, but the header has 7"),
        ("line.csv", format!("{head}1,0,0,0,0,0,0\n2,1,1,1,1,1,1\n3,2,2,2,2,2,2\n4,3,3,3,3,3,3\n"), "collinear"),
    ];
    for (name, text, needle) in cases {
        let path = write(&dir, name, &text);
        let out = handclasp(&["calibrate", "--points", &path]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(needle), "{name}: `{needle}` not in: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
    let out = handclasp(&["calibrate", "--points", "/nonexistent/p.csv"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/p.csv: cannot read"));
    let out = handclasp(&["calibrate", "--points", "tests/data/example_points.csv", "--method", "bogus"]);
    assert_eq!(out.status.code(), Some(2));
    let out = handclasp(&["calibrate", "--points", "tests/data/example_points.csv", "--sigma-mm", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    let _ = rng(0);
}

#[test]
fn the_ros_forms_round_trip_to_the_calibration() {
    use nalgebra::{Isometry3, Matrix4, Quaternion, Translation3, UnitQuaternion};
    let dir = scratch("emit");
    let (json, launch, urdf, yaml) =
        (dir.join("c.json"), dir.join("cal.launch.py"), dir.join("joint.urdf"), dir.join("cal.yaml"));
    let out = handclasp(&[
        "calibrate",
        "--points",
        "tests/data/example_points.csv",
        "--json",
        json.to_str().unwrap(),
        "--frame-a",
        "ur_base",
        "--frame-b",
        "kr_base",
        "--emit",
        "ros2-launch",
        launch.to_str().unwrap(),
        "--emit",
        "urdf-joint",
        urdf.to_str().unwrap(),
        "--emit",
        "yaml",
        yaml.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let m: Vec<f64> = v["base_a_from_base_b"]["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    let want = Matrix4::from_row_slice(&m);
    let close = |x: &Isometry3<f64>, what: &str| {
        let d = (x.to_homogeneous() - want).abs().max();
        assert!(d < 1e-8, "{what}: {d:e}\n{x}\n{want}");
    };
    // the URDF joint through urdf-rs and the kinematics: base_b's pose in base_a
    let joint = std::fs::read_to_string(&urdf).unwrap();
    assert!(joint.contains("<parent link=\"ur_base\"/>") && joint.contains("<child link=\"kr_base\"/>"));
    let cell = format!("<robot name=\"cell\"><link name=\"ur_base\"/><link name=\"kr_base\"/>{joint}</robot>");
    let robot = urdf_rs::read_from_string(&cell).unwrap();
    let chain = handclasp::kinematics::Chain::new(&robot, "ur_base", "kr_base").unwrap();
    close(&chain.base_from_tip(&[]), "urdf-joint");
    // the launch file's named arguments
    let text = std::fs::read_to_string(&launch).unwrap();
    let arg = |name: &str| -> String {
        let key = format!("\"--{name}\", \"");
        let at = text.find(&key).unwrap_or_else(|| panic!("no --{name}")) + key.len();
        text[at..].split('"').next().unwrap().to_string()
    };
    assert_eq!((arg("frame-id").as_str(), arg("child-frame-id").as_str()), ("ur_base", "kr_base"));
    let n = |k: &str| arg(k).parse::<f64>().unwrap();
    let q = UnitQuaternion::from_quaternion(Quaternion::new(n("qw"), n("qx"), n("qy"), n("qz")));
    close(&Isometry3::from_parts(Translation3::new(n("x"), n("y"), n("z")), q), "ros2-launch");
    // the YAML record: its rpy as URDF reads it, its quaternion, its frames and sigmas
    let y = std::fs::read_to_string(&yaml).unwrap();
    assert!(y.contains("parent_frame: ur_base\nchild_frame: kr_base\n"), "{y}");
    let field = |line: &str, key: &str| -> f64 {
        let l = y.lines().find(|l| l.starts_with(line)).unwrap();
        let at = l.find(&format!("{key}: ")).unwrap() + key.len() + 2;
        l[at..].split([',', '}']).next().unwrap().trim().parse().unwrap()
    };
    let t = Translation3::new(field("translation_m", "x"), field("translation_m", "y"), field("translation_m", "z"));
    let rpy = ["roll", "pitch", "yaw"].map(|k| field("rotation_rpy_rad", k));
    close(&Isometry3::from_parts(t, UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])), "yaml rpy");
    let q = ["w", "x", "y", "z"].map(|k| field("rotation_quaternion", k));
    close(
        &Isometry3::from_parts(t, UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))),
        "yaml q",
    );
    assert!(y.contains("sigma_1:\n  translation_mm: ["), "{y}");
}
