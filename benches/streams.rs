//! Reading a long ROS 2 bag: `cargo bench --bench streams`.
//!
//! `streams/read_1h_500hz` reads a 1-hour bag of two 6-joint robots, each publishing
//! `sensor_msgs/msg/JointState` at 500 Hz (3.6 million messages, B's with its finger joint),
//! as rosbag2's MCAP writer stores it (zstd chunks), and finds its 120 clasps: `read_bag`
//! then `find_clasps`, what `handclasp readings --bag` does. Target: under 10 s.
//!
//! The bag is written once into cargo's target tmp folder (`handclasp-bench-1h.mcap`, about 0.2 GB)
//! and reused while its size matches.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use handclasp::kinematics::{ChainSpec, RobotModel};
use handclasp::streams::{FindSettings, GripperCondition, cdr, find_clasps, read_bag};

const RATE_HZ: u64 = 500;
const SECONDS: u64 = 3600;
const CLASPS: u64 = 120;

/// Robot `r`'s joint positions at time `t` (s): 30 s per clasp, moving 25 s (a cosine ramp
/// to the next pose) and still 5 s, the gripper closed for the middle 3 s; 1e-5 rad of
/// encoder noise.
fn pose(r: usize, k: u64, j: usize) -> f64 {
    0.3 * ((k as f64 * 0.7 + j as f64 * 1.3 + r as f64 * 0.4).sin())
}

fn write(path: &Path) -> std::io::Result<()> {
    let f = BufWriter::new(std::fs::File::create(path)?);
    let mut w = mcap::Writer::new(f).map_err(std::io::Error::other)?;
    let schema = w
        .add_schema("sensor_msgs/msg/JointState", "ros2msg", cdr::JOINT_STATE_SCHEMA.as_bytes())
        .map_err(std::io::Error::other)?;
    let topics = ["/robot_a/joint_states", "/robot_b/joint_states"];
    let ids: Vec<u16> = topics
        .iter()
        .map(|t| w.add_channel(schema, t, "cdr", &BTreeMap::new()))
        .collect::<Result<_, _>>()
        .map_err(std::io::Error::other)?;
    let a: Vec<String> = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]
        .iter()
        .map(|n| format!("{n}_joint"))
        .collect();
    let mut b: Vec<String> = (1..=6).map(|i| format!("joint_a{i}")).collect();
    b.push("finger_1_joint".into());
    let mut noise = 0x2011u64;
    let mut gauss = move || {
        // a cheap uniform sum (Irwin-Hall, 4 terms), scaled to unit variance
        let mut s = 0.0;
        for _ in 0..4 {
            noise ^= noise << 13;
            noise ^= noise >> 7;
            noise ^= noise << 17;
            s += (noise >> 11) as f64 / (1u64 << 53) as f64;
        }
        (s - 2.0) * (3.0f64).sqrt()
    };
    let period = SECONDS / CLASPS;
    let mut seq = 0u32;
    for i in 0..SECONDS * RATE_HZ {
        let t_ns = i * 1_000_000_000 / RATE_HZ;
        let t = t_ns as f64 * 1e-9;
        let k = (t / period as f64) as u64;
        let phase = t - (k * period) as f64;
        let moving = phase < 25.0;
        let s = if moving { 0.5 - 0.5 * (std::f64::consts::PI * phase / 25.0).cos() } else { 1.0 };
        let closed = (26.0..29.0).contains(&phase);
        for (r, names) in [&a, &b].into_iter().enumerate() {
            let mut q: Vec<f64> = (0..6)
                .map(|j| {
                    let (from, to) = (pose(r, k, j), pose(r, k + 1, j));
                    from + (to - from) * s + 1e-5 * gauss()
                })
                .collect();
            if r == 1 {
                q.push(if closed { 0.025 } else { 0.012 });
            }
            let data = cdr::encode_joint_state(t_ns, "", names, &q);
            let header =
                mcap::records::MessageHeader { channel_id: ids[r], sequence: seq, log_time: t_ns, publish_time: t_ns };
            seq = seq.wrapping_add(1);
            w.write_to_known_channel(&header, &data).map_err(std::io::Error::other)?;
        }
    }
    w.finish().map_err(std::io::Error::other)?;
    drop(w);
    Ok(())
}

fn bag() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("handclasp-bench-1h.mcap");
    let done = dir.join("handclasp-bench-1h.mcap.size");
    let recorded = std::fs::read_to_string(&done).ok().and_then(|s| s.trim().parse::<u64>().ok());
    if recorded.is_none() || recorded != std::fs::metadata(&path).ok().map(|m| m.len()) {
        eprintln!("writing {} (once) ...", path.display());
        write(&path).expect("the bench bag");
        let mut f = std::fs::File::create(&done).unwrap();
        writeln!(f, "{}", std::fs::metadata(&path).unwrap().len()).unwrap();
    }
    path
}

fn bench(c: &mut Criterion) {
    let path = bag();
    let spec = ChainSpec::default();
    let a = RobotModel::load(Path::new("robots/ur5e.urdf"), Some(Path::new("robots/probe.urdf")), &spec).unwrap();
    let b =
        RobotModel::load(Path::new("robots/kr6r900sixx.urdf"), Some(Path::new("robots/gripper.urdf")), &spec).unwrap();
    let settings = FindSettings {
        gripper: Some("b.finger_1_joint>0.02".parse::<GripperCondition>().unwrap()),
        ..FindSettings::default()
    };
    let none = BTreeMap::new();
    let read = || {
        let streams = read_bag(&path, ("/robot_a/joint_states", "/robot_b/joint_states"), (&none, &none)).unwrap();
        find_clasps((&a, &b), (&streams.0, &streams.1), &settings).unwrap().clasps
    };
    let found = read();
    assert_eq!(found.len() as u64, CLASPS, "the bench bag's clasps");
    let mut g = c.benchmark_group("streams");
    g.sample_size(10);
    g.bench_function("read_1h_500hz", |b| b.iter(read));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
