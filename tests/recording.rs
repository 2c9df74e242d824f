//! Rerun recordings (issue 5): the default scene recorded to a file, decoded back with
//! rerun's own decoder, and the expected entities found with the expected row counts.

use std::collections::HashMap;

use rerun::external::re_log_encoding::Decoder;
use rerun::log::{Chunk, LogMsg};

use crate::cli_calibrate::{handclasp, scratch};

/// Rows per entity path (recording store only), and the instance count of each entity's last row.
fn decode(path: &std::path::Path) -> (HashMap<String, usize>, HashMap<String, Vec<String>>, bool) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut rows: HashMap<String, usize> = HashMap::new();
    let mut timelines: HashMap<String, Vec<String>> = HashMap::new();
    let mut blueprint = false;
    for msg in Decoder::<LogMsg>::decode_eager(file).unwrap() {
        let msg = msg.unwrap();
        if let LogMsg::ArrowMsg(store, arrow) = &msg {
            if store.is_blueprint() {
                blueprint = true;
                continue;
            }
            let chunk = Chunk::from_arrow_msg(arrow).unwrap();
            let name = chunk.entity_path().to_string();
            *rows.entry(name.clone()).or_default() += chunk.num_rows();
            let t = timelines.entry(name).or_default();
            for tl in chunk.timelines().keys() {
                if !t.contains(&tl.to_string()) {
                    t.push(tl.to_string());
                }
            }
        }
    }
    (rows, timelines, blueprint)
}

#[test]
fn the_default_scene_recording_has_the_cell_the_clasps_and_the_errors() {
    let dir = scratch("recording");
    let rrd = dir.join("default.rrd");
    let out =
        handclasp(&["run", "scenes/default.toml", "--out", dir.to_str().unwrap(), "--rrd", rrd.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let size = std::fs::metadata(&rrd).unwrap().len();
    // 2.0 MB today (12 clasps, 24 s of cell time); 6 MB leaves room for the seed's spread
    // and catches a recording that logs every step undecimated (four times the rows)
    assert!(size < 6 * 1024 * 1024, "recording is {size} bytes");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    let clasps = result["clasps_used"].as_u64().unwrap() as usize;
    let steps = result["steps"].as_u64().unwrap() as usize;
    // where the simulated time went: every phase of a clasp that takes time in this cell,
    // summing to the run's simulated time less the cell's first settle (under a second);
    // the approach is `motion.approach_s` = 0.4 s a clasp, to a step (1/240 s) per clasp
    let phases = result["phase_time_s"].as_object().expect("phase_time_s");
    let sim_s = result["sim_time_s"].as_f64().expect("sim_time_s");
    let total: f64 = phases.values().map(|v| v.as_f64().unwrap()).sum();
    assert!(total <= sim_s + 1e-9 && sim_s - total < 1.0, "phases {total} s of {sim_s} s");
    for p in ["move-a", "stand-off", "approach", "close", "float", "release"] {
        assert!(phases[p].as_f64().unwrap() > 0.0, "{p}: {phases:?}");
    }
    let approach = phases["approach"].as_f64().unwrap();
    assert!((approach - 0.4 * clasps as f64).abs() <= clasps as f64 / 240.0 + 1e-6, "approach {approach} s");
    assert!(String::from_utf8_lossy(&out.stdout).contains("simulated s per clasp by phase: move-a "));
    let (rows, timelines, blueprint) = decode(&rrd);
    let find = |suffix: &str| rows.iter().find(|(k, _)| k.ends_with(suffix)).map(|(_, v)| *v);
    // link poses on the sim_time timeline, decimated from 240 Hz to 60 Hz
    let forearm = find("/world/a/forearm_link").expect("A's forearm poses");
    assert!((forearm as i64 - (steps / 4) as i64).abs() <= 1, "{forearm} pose rows for {steps} steps");
    assert!(timelines.iter().any(|(k, t)| k.ends_with("/world/a/forearm_link") && t.contains(&"sim_time".to_string())));
    assert!(find("/world/b/finger_1").is_some(), "finger poses");
    assert!(find("/world/a/probe_tcp/collision_0").is_some(), "probe geometry");
    // one misalignment row per successful clasp, on the clasp timeline
    assert_eq!(find("/world/clasps/misalignment"), Some(clasps));
    assert!(
        timelines.iter().any(|(k, t)| k.ends_with("/world/clasps/misalignment") && t.contains(&"clasp".to_string()))
    );
    // the per-clasp truth series: misalignment, centring and slip, one row per clasp
    for k in ["misalignment_mm", "centring_mm", "slip_mm"] {
        assert_eq!(find(&format!("/clasps/{k}")), Some(clasps), "{k}");
    }
    // error series per solver, one value per clasp from the fourth on
    for m in ["gan-dai", "horn", "svd", "refined"] {
        assert_eq!(find(&format!("/errors/translation_mm/{m}")), Some(clasps - 3), "{m}");
        assert_eq!(find(&format!("/errors/rotation_deg/{m}")), Some(clasps - 3), "{m}");
    }
    assert_eq!(find("/report"), Some(1), "the report document");
    assert!(find("/world/contacts").is_some(), "contact points");
    assert!(find("/world/tcp/b/commanded").is_some() && find("/world/tcp/b/actual").is_some());
    // the close-up view's origin follows B's clasp centre through the whole run
    let follow = find("/world/clasp_follow").expect("the clasp-follow frame");
    assert_eq!(follow, forearm, "one pose of the follow frame per logged frame, as the links'");
    assert!(blueprint, "a default blueprint");
}

#[test]
fn a_stress_campaign_recording_has_the_trials_and_the_error_bands() {
    let dir = scratch("stress-recording");
    let rrd = dir.join("campaign.rrd");
    let out = handclasp(&[
        "stress",
        "scenes/default.toml",
        "--sweep",
        "controller.grip_force_n=5:8:2",
        "--trials",
        "2",
        "--set",
        "clasps.count=4",
        "--jobs",
        "2",
        "--out",
        dir.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let trials: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("trials.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(trials.len(), 4);
    let calibrated = |solver: &str| trials.iter().filter(|t| t["solvers"].get(solver).is_some()).count();
    let (rows, timelines, _) = decode(&rrd);
    let key = "controller.grip_force_n";
    // one row per trial on the `trial` timeline; two values of the key on its own timeline
    assert_eq!(rows.get("/stress/trials/misalignment_mm"), Some(&4), "{rows:?}");
    assert_eq!(rows.get(&format!("/stress/trials/{key}")), Some(&4), "{rows:?}");
    assert_eq!(rows.get(&format!("/stress/by_key/{key}/value")), Some(&2), "{rows:?}");
    for solver in ["gan-dai", "horn", "svd", "refined"] {
        let n = calibrated(solver);
        assert!(n > 0, "{solver} calibrated no trial");
        assert_eq!(rows.get(&format!("/stress/trials/translation_mm/{solver}")), Some(&n), "{solver}");
        for band in ["median", "p05", "p95"] {
            let path = format!("/stress/by_key/{key}/translation_mm/{solver}/{band}");
            assert_eq!(rows.get(&path), Some(&2), "{path}: {rows:?}");
            assert_eq!(timelines.get(&path).map(|t| t.contains(&key.to_string())), Some(true), "{path}");
        }
    }
    assert!(timelines["/stress/trials/misalignment_mm"].contains(&"trial".to_string()));
}
