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
