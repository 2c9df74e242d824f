//! `handclasp readings`: clasps found in joint streams. The bag fixture was written by the
//! official ROS 2 MCAP tooling (`tests/data/make_bag.py`, PyPI mcap-ros2-support 0.6.0), not by
//! handclasp; the log fixture holds the same samples.

use std::path::Path;

use crate::cli_calibrate::{handclasp, scratch};

const BAG: &str = "tests/data/two_robots.mcap";
const TOPICS: [&str; 4] = ["--topic", "a=/robot_a/joint_states", "--topic", "b=/robot_b/joint_states"];

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn readings(extra: &[&str]) -> std::process::Output {
    let mut args = vec!["readings", "--scene", "scenes/default.toml"];
    args.extend_from_slice(extra);
    handclasp(&args)
}

#[test]
fn a_bag_from_the_ros2_tooling_gives_its_clasps_and_the_logs_readings() {
    let dir = scratch("streams-bag");
    let (from_bag, from_log) = (dir.join("bag.csv"), dir.join("log.csv"));
    let mut args = vec!["--bag", BAG];
    args.extend_from_slice(&TOPICS);
    args.extend_from_slice(&["--gripper", "b.finger_1_joint>0.02", "--out", from_bag.to_str().unwrap()]);
    let o = readings(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    // robot A's driver prefixes its joints: stripped, and said so
    assert!(stderr(&o).contains("prefix `left_`, stripped"), "{}", stderr(&o));
    let o = readings(&[
        "--log",
        "tests/data/two_robots_log.csv",
        "--time-column",
        "t",
        "--gripper",
        "b.finger_1_joint>0.02",
        "--out",
        from_log.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (b, l) = (rows(&from_bag), rows(&from_log));
    // exactly the 12 clasps: not the still start, nor the pause with the gripper open
    assert_eq!(b.len(), 12);
    assert_eq!(l.len(), 12);
    for (rb, rl) in b.iter().zip(&l) {
        for (x, y) in rb.iter().zip(rl) {
            assert!((x - y).abs() <= 1e-9, "bag {x} vs log {y}");
        }
    }
    // each clasp's mean over its window: the generating readings to the noise's mean
    // (1e-6 rad per sample, 40 to 97 samples: 5 sigma of the mean is under 1e-6)
    let truth = rows(Path::new("tests/data/example_readings.csv"));
    for (rb, rt) in b.iter().zip(&truth) {
        for (x, y) in rb.iter().zip(rt) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
    }
    // the bag folder `ros2 bag record` writes (metadata.yaml beside NAME_0.mcap) reads the same
    let folder = dir.join("rosbag2_2026_12_21-03_00_00");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(folder.join("metadata.yaml"), "rosbag2_bagfile_information: {}\n").unwrap();
    std::fs::copy(BAG, folder.join("rosbag2_2026_12_21-03_00_00_0.mcap")).unwrap();
    let from_folder = dir.join("folder.csv");
    let mut args = vec!["--bag", folder.to_str().unwrap()];
    args.extend_from_slice(&TOPICS);
    args.extend_from_slice(&["--gripper", "b.finger_1_joint>0.02", "--out", from_folder.to_str().unwrap()]);
    assert!(readings(&args).status.success());
    assert_eq!(rows(&from_folder), b);
    // without the gripper condition the still start counts as well, and the open pause
    // (right after clasp 6, at the same pose) lengthens clasp 6's window
    let mut args = vec!["--bag", BAG];
    args.extend_from_slice(&TOPICS);
    let any = dir.join("any.csv");
    args.extend_from_slice(&["--out", any.to_str().unwrap()]);
    let o = readings(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rows(&any).len(), 13);
}

#[test]
fn a_noisy_bag_at_other_rates_and_prefixes_gives_exactly_its_clasps() {
    // `make_bag.py --noisy`: A at 500 Hz as `robot_a/...`, B at 30 Hz as `kr6_...`, 1e-4 rad of
    // noise on every sample (a range over a clasp's 0.6 s of about 6e-4 rad, three times the
    // default tolerance), 8 clasps and a pause with the gripper open
    let dir = scratch("streams-noisy");
    let (out, json) = (dir.join("r.csv"), dir.join("r.json"));
    let mut args = vec!["--bag", "tests/data/noisy_robots.mcap"];
    args.extend_from_slice(&TOPICS);
    args.extend_from_slice(&["--gripper", "b.kr6_finger_1_joint>0.02", "--out", out.to_str().unwrap()]);
    args.extend_from_slice(&["--json", json.to_str().unwrap()]);
    let o = readings(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("prefix `robot_a/`, stripped") && e.contains("prefix `kr6_`, stripped"), "{e}");
    assert!(e.contains("robot a: the stream is noisy") && e.contains("robot b: the stream is noisy"), "{e}");
    let found = rows(&out);
    assert_eq!(found.len(), 8, "exactly the 8 clasps, not the open pause");
    // each joint's estimated noise within 25 % of the 1e-4 it was written with
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for robot in ["a", "b"] {
        for c in v["still"][robot].as_array().unwrap() {
            let sd = c["noise_sd"].as_f64().unwrap();
            assert!((sd / 1e-4 - 1.0).abs() < 0.25, "{robot}: {c}");
        }
    }
    // each reading the generating one to 5 sd of its window's mean: 1e-4 / sqrt(n)
    let truth = rows(Path::new("tests/data/example_readings.csv"));
    let clasps = v["clasps"].as_array().unwrap();
    for ((rf, rt), c) in found.iter().zip(&truth).zip(clasps) {
        let n = [c["samples"][0].as_f64().unwrap(), c["samples"][1].as_f64().unwrap()];
        for (k, (x, y)) in rf.iter().zip(rt).enumerate() {
            let sd_mean = 1e-4 / n[usize::from(k >= 6)].sqrt();
            assert!((x - y).abs() < 5.0 * sd_mean, "joint {k}: {x} vs {y} (n = {n:?})");
        }
    }
}

#[test]
fn bad_bags_and_logs_are_exit_2_naming_the_cause() {
    let dir = scratch("streams-bad");
    let out = dir.join("r.csv");
    let o = |extra: &[&str]| {
        let mut args = extra.to_vec();
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        readings(&args)
    };
    // a topic that is not there
    let r = o(&["--bag", BAG, "--topic", "a=/left/joint_states", "--topic", "b=/robot_b/joint_states"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("topic `/left/joint_states` is not in the bag")
            && stderr(&r).contains("/robot_a/joint_states"),
        "{}",
        stderr(&r)
    );
    // B's topic for robot A: its joints are not A's
    let r = o(&["--bag", BAG, "--topic", "a=/robot_b/joint_states", "--topic", "b=/robot_b/joint_states"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("robot a: joint `shoulder_pan_joint` is not in its stream") && stderr(&r).contains("--map"),
        "{}",
        stderr(&r)
    );
    // a dwell no clasp lasts
    let mut args = vec!["--bag", BAG];
    args.extend_from_slice(&TOPICS);
    args.extend_from_slice(&["--dwell-s", "5"]);
    let r = o(&args);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains("0 clasps found, at least 4 needed"), "{}", stderr(&r));
    // a bag cut short
    let bytes = std::fs::read(BAG).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let mut args = vec!["--bag", cut.to_str().unwrap()];
    args.extend_from_slice(&TOPICS);
    let r = o(&args);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("cut short"), "{}", stderr(&r));
    // other storage than MCAP, named: rosbag2's SQLite, a ROS 1 bag, a folder without MCAP
    let db3 = dir.join("cell_0.db3");
    std::fs::write(&db3, b"SQLite format 3\0 and so on").unwrap();
    let ros1 = dir.join("cell.bag");
    std::fs::write(&ros1, b"#ROSBAG V2.0\n and so on").unwrap();
    let folder = dir.join("sqlite_bag");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(folder.join("metadata.yaml"), "rosbag2_bagfile_information: {}\n").unwrap();
    std::fs::copy(&db3, folder.join("sqlite_bag_0.db3")).unwrap();
    for (bag, says) in [
        (&db3, "rosbag2's SQLite storage (.db3), not MCAP"),
        (&ros1, "this is a ROS 1 bag"),
        (&folder, "the bag folder holds rosbag2's SQLite storage"),
    ] {
        let mut args = vec!["--bag", bag.to_str().unwrap()];
        args.extend_from_slice(&TOPICS);
        let r = o(&args);
        assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
        assert!(stderr(&r).contains(says), "{}", stderr(&r));
    }
    // time going backwards in a log
    let text = std::fs::read_to_string("tests/data/two_robots_log.csv").unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // line 201's sample stamped at 0.5 s, after samples at over 1 s
    let rest = lines[200].split_once(',').unwrap().1.to_string();
    lines[200] = format!("0.5,{rest}");
    let back = dir.join("back.csv");
    std::fs::write(&back, lines.join("\n") + "\n").unwrap();
    let r = o(&["--log", back.to_str().unwrap(), "--time-column", "t"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains(":201: time goes backwards"), "{}", stderr(&r));
}

#[test]
fn the_testbed_bag_gives_the_runs_clasps_and_calibration() {
    let dir = scratch("streams-sim");
    let (bag, run) = (dir.join("run.mcap"), dir.join("run"));
    let o = handclasp(&["run", "scenes/default.toml", "--bag", bag.to_str().unwrap(), "--out", run.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let found = dir.join("found.csv");
    let mut args = vec!["--bag", bag.to_str().unwrap()];
    args.extend_from_slice(&TOPICS);
    // the testbed reads a clasp once it has settled twice (the float's settle, then the
    // seated one, each over `settle_window_s` = 0.1 s) and opens at once: its clasps stand
    // still 0.20 to 0.27 s (seeds 1-8), so the dwell here is the settle window, not the
    // default 0.2 s a real cell's pause of a second or more clears
    args.extend_from_slice(&["--dwell-s", "0.1"]);
    args.extend_from_slice(&["--gripper", "b.finger_1_joint>0.02", "--out", found.to_str().unwrap()]);
    let o = readings(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rows(&found).len(), 12, "exactly the run's clasps");
    // and without the gripper's condition too: the testbed stands still nowhere else
    let any = dir.join("any.csv");
    let mut args = vec!["--bag", bag.to_str().unwrap()];
    args.extend_from_slice(&TOPICS);
    args.extend_from_slice(&["--dwell-s", "0.1", "--out", any.to_str().unwrap()]);
    assert!(readings(&args).status.success());
    assert_eq!(rows(&any).len(), 12, "no pause that is not a clasp");
    let json = dir.join("cal.json");
    let o = handclasp(&[
        "calibrate",
        "--scene",
        "scenes/default.toml",
        "--readings",
        found.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = |p: &Path| -> Vec<f64> {
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v["base_a_from_base_b"]["translation_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let (a, b) = (t(&json), t(&run.join("result.json")));
    // the bag's mean over each still window against the run's one reading per clasp: the
    // encoders' noise (3e-6 rad sd) and the float's last creep, measured at 0.003 to 0.017 mm
    // over seeds 1-8 (session 19)
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 0.05e-3, "{a:?} vs {b:?}");
    }
}
