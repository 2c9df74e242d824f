//! `handclasp stress`: a small campaign's outputs, kill -9 and resume, jobs and shards that
//! do not change the results, a campaign over seeds alone whose stored seeds replay. Campaigns here are 2 grid points x 3 trials of
//! 4-clasp runs (about 0.4 s of wall time each).

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crate::cli_calibrate::{handclasp, scratch};

const BASE: [&str; 8] = [
    "stress",
    "scenes/default.toml",
    "--sweep",
    "controller.grip_force_n=5:8:2",
    "--trials",
    "3",
    "--set",
    "clasps.count=4",
];

fn campaign(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    handclasp(&args)
}

fn lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("trials.jsonl")).unwrap_or_default().lines().map(String::from).collect()
}

#[test]
fn a_small_campaign_writes_trials_summaries_and_plots() {
    let dir = scratch("stress-small");
    let out = campaign(&dir, &["--jobs", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let l = lines(&dir);
    assert_eq!(l.len(), 6);
    let mut keys = BTreeSet::new();
    let mut full = 0;
    for line in &l {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        for k in ["grid_point", "trial", "seed", "solvers", "misalignment_mm", "slip_mm", "failed_clasps"] {
            assert!(v.get(k).is_some(), "trial lacks {k}: {line}");
        }
        // a trial whose clasps failed may leave too few for some solvers, or for all (`error`)
        let complete = v["error"].is_null() && v["failed_clasps"].as_array().unwrap().is_empty();
        for m in ["gan-dai", "horn", "svd", "refined"] {
            match v["solvers"][m]["translation_mm"].as_f64() {
                // a calibration of this cell: the optimal solvers within the scene's tolerance
                // (2 mm, 0.2 deg; 4-clasp campaigns of 50 seeds reach 1.6 mm); Gan & Dai's
                // exact 4-clasp solution amplifies the noise (10 mm here at times: see "How good
                // is Gan & Dai"), so it is only held to a finite answer
                Some(t) => {
                    let r = v["solvers"][m]["rotation_deg"].as_f64().unwrap();
                    assert!(t.is_finite() && r.is_finite(), "{m}: {t} mm, {r} deg: {line}");
                    if m != "gan-dai" {
                        assert!(t < 2.0 && r < 0.2, "{m}: {t} mm, {r} deg: {line}");
                    }
                }
                None => assert!(!complete, "a complete trial lacks {m}: {line}"),
            }
        }
        full += usize::from(complete);
        keys.insert((
            v["grid_point"]["controller.grip_force_n"].as_f64().unwrap().to_bits(),
            v["trial"].as_u64().unwrap(),
        ));
    }
    assert_eq!(keys.len(), 6, "every (grid point, trial) once");
    assert!(full >= 3, "only {full} of 6 trials had every clasp succeed");
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 4, "{csv}");
    assert!(csv.lines().next().unwrap().contains("translation_mm_p95"));
    // each solver's "within tolerance" is its own trials' share within the scene's 2 mm and
    // 0.2 deg, not the verdict method's
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for row in csv.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let (solver, grip) = (f[col("solver")], f[col("controller.grip_force_n")].parse::<f64>().unwrap());
        let ts: Vec<serde_json::Value> = l
            .iter()
            .map(|x| serde_json::from_str::<serde_json::Value>(x).unwrap())
            .filter(|v| v["grid_point"]["controller.grip_force_n"].as_f64() == Some(grip))
            .collect();
        let within = ts
            .iter()
            .filter(|v| {
                let e = &v["solvers"][solver];
                e["translation_mm"].as_f64().is_some_and(|t| t <= 2.0)
                    && e["rotation_deg"].as_f64().is_some_and(|r| r <= 0.2)
            })
            .count() as f64
            / ts.len() as f64;
        let stated: f64 = f[col("within_tolerance")].parse().unwrap();
        // (the CSV states it to 4 decimals)
        assert!((stated - within).abs() <= 5e-5, "{solver} at {grip} N: {stated} vs {within}");
    }
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("| refined |"));
    let png = std::fs::read(dir.join("error_vs_controller_grip_force_n.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000, "the plot has content");
    // the same campaign with one job gives the same trials, as a set of lines
    let one = scratch("stress-one-job");
    let out = campaign(&one, &["--jobs", "1"]);
    assert!(out.status.success());
    let (a, b): (BTreeSet<String>, BTreeSet<String>) =
        (lines(&dir).into_iter().collect(), lines(&one).into_iter().collect());
    assert_eq!(a, b);
    assert_eq!(std::fs::read_to_string(one.join("summary.csv")).unwrap(), csv);
    // shards 1/2 and 2/2, merged, are the whole campaign
    let (s1, s2, merged) = (scratch("stress-shard1"), scratch("stress-shard2"), scratch("stress-merged"));
    assert!(campaign(&s1, &["--shard", "1/2", "--jobs", "1"]).status.success());
    assert!(campaign(&s2, &["--shard", "2/2", "--jobs", "1"]).status.success());
    assert_eq!(lines(&s1).len() + lines(&s2).len(), 6);
    let out =
        handclasp(&["stress", "merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(merged.join("summary.csv")).unwrap(), csv);
}

#[test]
fn a_killed_campaign_resumes_without_repeating_or_losing_a_trial() {
    let reference = scratch("stress-reference");
    assert!(campaign(&reference, &["--jobs", "2"]).status.success());
    let dir = scratch("stress-killed");
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend_from_slice(&["--out", dir.to_str().unwrap(), "--jobs", "1"]);
    let mut child =
        Command::new(env!("CARGO_BIN_EXE_handclasp")).args(&args).stderr(std::process::Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    while lines(&dir).len() < 2 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let before = lines(&dir).len();
    assert!((2..6).contains(&before), "killed after {before} trials");
    // a torn last line, as a kill in the middle of a write would leave
    let path = dir.join("trials.jsonl");
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str("{\"grid_point\":{\"controller.grip_");
    std::fs::write(&path, text).unwrap();
    let out = campaign(&dir, &["--jobs", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let l = lines(&dir);
    assert_eq!(l.len(), 6, "every trial exactly once");
    let set: BTreeSet<String> = l.into_iter().collect();
    assert_eq!(set.len(), 6);
    let reference_set: BTreeSet<String> = lines(&reference).into_iter().collect();
    assert_eq!(set, reference_set);
    assert_eq!(
        std::fs::read_to_string(dir.join("summary.csv")).unwrap(),
        std::fs::read_to_string(reference.join("summary.csv")).unwrap()
    );
    // a folder of another campaign is refused
    let out = handclasp(&[
        "stress",
        "scenes/default.toml",
        "--sweep",
        "controller.grip_force_n=5:8:3",
        "--trials",
        "3",
        "--set",
        "clasps.count=4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another campaign"));
}

#[test]
fn bad_sweeps_are_refused_before_any_trial() {
    let dir = scratch("stress-bad");
    for (sweep, needle) in [
        ("physics.nope=1:2:2", "no key `nope`"),
        ("physics.dt_s=a:1:2", "is not a number"),
        ("physics.dt_s=1:2:0", "COUNT"),
    ] {
        let out = handclasp(&[
            "stress",
            "scenes/default.toml",
            "--sweep",
            sweep,
            "--trials",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{sweep}: {stderr}");
        assert!(stderr.contains(needle), "{sweep}: `{needle}` not in {stderr}");
    }
}

#[test]
fn a_campaign_over_seeds_alone_runs_and_its_stored_seed_replays() {
    // No sweep: one grid point, seeds only (the first campaign a user runs on a cell). The
    // summary and the error distribution plot are written, and `run --seed` with a seed copied
    // from trials.jsonl reproduces that trial's error exactly.
    let dir = scratch("stress-seeds");
    let out = handclasp(&[
        "stress",
        "scenes/default.toml",
        "--trials",
        "2",
        "--set",
        "clasps.count=4",
        "--jobs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let l = lines(&dir);
    assert_eq!(l.len(), 2);
    assert!(dir.join("error_cdf.png").is_file());
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 4, "a header and one row per solver: {summary}");
    let t: serde_json::Value = serde_json::from_str(&l[0]).unwrap();
    let seed = t["seed"].as_u64().unwrap();
    assert!(seed >= 1 << 40, "a hashed seed, not a small one: {seed}");
    let replay = dir.join("replay");
    let out = handclasp(&[
        "run",
        "scenes/default.toml",
        "--seed",
        &seed.to_string(),
        "--set",
        "clasps.count=4",
        "--out",
        replay.to_str().unwrap(),
    ]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(replay.join("result.json")).unwrap()).unwrap();
    let stored = t["solvers"]["refined"]["translation_mm"].as_f64().unwrap();
    let again = r["errors_by_method"]["refined"]["translation_mm"].as_f64().unwrap();
    assert_eq!(stored.to_bits(), again.to_bits(), "stored {stored} mm, replayed {again} mm");
}

#[test]
fn a_campaign_knows_what_it_holds() {
    let dir = scratch("stress-identity");
    let robots = std::fs::canonicalize("robots").unwrap();
    let text = std::fs::read_to_string("scenes/default.toml")
        .unwrap()
        .replace("\"../robots/", &format!("\"{}/", robots.display()));
    let scene = dir.join("s.toml");
    std::fs::write(&scene, &text).unwrap();
    let out = dir.join("c");
    let run = |scene: &Path, extra: &[&str]| {
        let mut args = vec!["stress", scene.to_str().unwrap(), "--trials", "2", "--set", "clasps.count=4"];
        args.extend_from_slice(&["--out", out.to_str().unwrap(), "--jobs", "2"]);
        args.extend_from_slice(extra);
        handclasp(&args)
    };
    let o = run(&scene, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first = lines(&out);
    assert_eq!(first.len(), 2);
    assert!(first.iter().all(|l| l.contains("\"fingerprint\":\"")), "{first:?}");
    // the same scene spelled another way is the same campaign: it resumes, runs nothing again
    let spelled = dir.join(".").join("s.toml");
    let o = run(&spelled, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(lines(&out), first);
    // an edited scene is another campaign, and the refusal names what differs
    std::fs::write(&scene, text.replace("grip_force_n = 8.0", "grip_force_n = 7.0")).unwrap();
    let o = run(&scene, &[]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("another campaign") && e.contains("the scene file's contents"), "{e}");
    std::fs::write(&scene, &text).unwrap();
    // without its campaign.json the trials still say whose they are
    std::fs::remove_file(out.join("campaign.json")).unwrap();
    let o = run(&scene, &["--set", "controller.grip_force_n=4.0"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("2 of its 2 trials are of another campaign"), "{e}");
    assert_eq!(lines(&out), first);
    // a second writer is refused while the first holds the folder
    let o = run(&scene, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c = handclasp::stress::read_manifest(&out).unwrap();
    let held = handclasp::stress::Store::open(&out, &c).unwrap();
    let o = run(&scene, &[]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("another handclasp process"), "{e}");
    drop(held);
    // one shard of two, merged alone or compared, is marked partial
    let shard = dir.join("shard1");
    let mut args = vec!["stress", scene.to_str().unwrap(), "--trials", "2", "--set", "clasps.count=4"];
    args.extend_from_slice(&["--shard", "1/2", "--out", shard.to_str().unwrap()]);
    let o = handclasp(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merged = dir.join("merged");
    let o = handclasp(&["stress", "merge", shard.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("PARTIAL: 1 of 2 trials"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(std::fs::read_to_string(merged.join("summary.md")).unwrap().contains("PARTIAL: 1 of 2 trials"));
    let plot = dir.join("cmp.png");
    let o = handclasp(&[
        "stress",
        "compare",
        shard.to_str().unwrap(),
        out.to_str().unwrap(),
        "--out",
        plot.to_str().unwrap(),
    ]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(table.contains("PARTIAL: 1 of 2 planned"), "{table}");
}

#[test]
fn every_trial_runs_from_the_scene_text_the_campaign_was_defined_with() {
    // the scene read once: a trial after the file is overwritten runs the campaign's scene,
    // bit for bit the trial of the untouched file
    let dir = scratch("stress-text-once");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    let text = std::fs::read_to_string("scenes/default.toml").unwrap();
    let text = text.replace("../robots/", &format!("{}/robots/", env!("CARGO_MANIFEST_DIR")));
    std::fs::write(&scene, &text).unwrap();
    let fixed = vec![("clasps.count".to_string(), "4".to_string())];
    let define =
        || handclasp::stress::Campaign::define(&scene, "default".into(), 2011, &[], fixed.clone(), vec![], 1).unwrap();
    let c = define();
    let t = &c.trials(None)[0];
    let before = handclasp::stress::run_trial(&c, t);
    assert!(before.error.is_none(), "{:?}", before.error);
    std::fs::write(&scene, "this is no scene").unwrap();
    let after = handclasp::stress::run_trial(&c, t);
    assert!(after.error.is_none(), "the trial read the file again: {:?}", after.error);
    let json = |r: &handclasp::stress::TrialResult| {
        let mut v = serde_json::to_value(r).unwrap();
        v.as_object_mut().unwrap().retain(|k, _| !k.contains("wall"));
        v
    };
    assert_eq!(json(&before), json(&after));
    // a campaign defined from the overwritten file refuses it, naming the file
    let bad = handclasp::stress::run_trial(&define(), t);
    assert!(bad.error.as_deref().is_some_and(|e| e.contains("scene.toml")), "{:?}", bad.error);
}
