//! The streams' files: ROS 2 bags (MCAP files, or the folder `ros2 bag record` writes; SQLite
//! and ROS 1 bags refused naming the conversion), timestamped CSV logs, and the bag `run --bag`
//! writes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{Stream, StreamError, cdr};
use crate::kinematics::{JointKind, RobotModel};

/// Renames joints of a stream: `(robot, from, to)` entries for this robot.
pub(super) fn map_names(names: &[String], map: &BTreeMap<String, String>) -> Vec<String> {
    names.iter().map(|n| map.get(n).cloned().unwrap_or_else(|| n.clone())).collect()
}

/// The MCAP files of a bag: the file itself, or in a bag folder as `ros2 bag record` writes
/// it (`metadata.yaml` beside `NAME_0.mcap`, `NAME_1.mcap`, ... when split), in their
/// split order. Other storage is named: rosbag2's SQLite (`.db3`) and ROS 1 bags.
pub fn bag_files(path: &Path) -> Result<Vec<PathBuf>, StreamError> {
    let file = |p: &Path, message: String| StreamError::File { path: p.to_path_buf(), message };
    let sqlite = "rosbag2's SQLite storage (.db3), not MCAP: record with `ros2 bag record -s mcap`, or convert \
                  with `ros2 bag convert`";
    if path.is_dir() {
        let entries = std::fs::read_dir(path).map_err(|e| file(path, format!("cannot read the folder: {e}")))?;
        let mut mcap = Vec::new();
        let mut db3 = false;
        for e in entries {
            let p = e.map_err(|e| file(path, format!("cannot read the folder: {e}")))?.path();
            match p.extension().and_then(|x| x.to_str()) {
                Some("mcap") => mcap.push(p),
                Some("db3") => db3 = true,
                _ => {}
            }
        }
        if mcap.is_empty() {
            return Err(file(
                path,
                if db3 { format!("the bag folder holds {sqlite}") } else { "the folder holds no .mcap file".into() },
            ));
        }
        // split files end in _<index>: order by it, not by the name's text (_10 after _9)
        let index = |p: &PathBuf| {
            let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            stem.rsplit_once('_').and_then(|(_, k)| k.parse::<u64>().ok())
        };
        mcap.sort_by(|x, y| index(x).cmp(&index(y)).then_with(|| x.cmp(y)));
        return Ok(mcap);
    }
    let mut head = [0u8; 16];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .map_err(|e| file(path, format!("cannot read: {e}")))?;
    if head[..n].starts_with(b"SQLite format 3") {
        return Err(file(path, format!("this is {sqlite}")));
    }
    if head[..n].starts_with(b"#ROSBAG V") {
        return Err(file(
            path,
            "this is a ROS 1 bag: convert it to a ROS 2 MCAP bag (for example with the `rosbags-convert` tool)".into(),
        ));
    }
    Ok(vec![path.to_path_buf()])
}

/// Reads both robots' `sensor_msgs/msg/JointState` topics from an MCAP bag (`topics`: A's,
/// B's), a file or a bag folder ([`bag_files`]). Message times are the header stamps; `maps`
/// rename joints per robot.
pub fn read_bag(
    path: &Path,
    topics: (&str, &str),
    maps: (&BTreeMap<String, String>, &BTreeMap<String, String>),
) -> Result<(Stream, Stream), StreamError> {
    let files = bag_files(path)?;
    let mut out = (
        Stream { source: format!("{}:{}", path.display(), topics.0), ..Default::default() },
        Stream { source: format!("{}:{}", path.display(), topics.1), ..Default::default() },
    );
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    for f in &files {
        read_mcap(f, topics, maps, &mut out, &mut seen)?;
    }
    for t in [topics.0, topics.1] {
        if !seen.contains_key(t) {
            let found: Vec<String> = seen.iter().map(|(t, s)| format!("{t} ({s})")).collect();
            return Err(StreamError::Topic {
                path: path.to_path_buf(),
                topic: t.into(),
                message: format!(
                    "is not in the bag (it holds {})",
                    if found.is_empty() { "no messages".into() } else { found.join(", ") }
                ),
            });
        }
    }
    Ok(out)
}

/// One MCAP file's messages of the two topics, appended to `out`; `seen` gathers topic ->
/// schema name.
pub(super) fn read_mcap(
    path: &Path,
    topics: (&str, &str),
    maps: (&BTreeMap<String, String>, &BTreeMap<String, String>),
    out: &mut (Stream, Stream),
    seen: &mut BTreeMap<String, String>,
) -> Result<(), StreamError> {
    let file = |message: String| StreamError::File { path: path.to_path_buf(), message };
    let bytes = std::fs::read(path).map_err(|e| file(format!("cannot read: {e}")))?;
    // a recording that did not finish (a killed `ros2 bag record`, a full disk) has no closing
    // magic: its messages so far are not the whole bag
    if bytes.len() >= 8 && !bytes.ends_with(b"\x89MCAP0\r\n") {
        return Err(file(
            "the bag is cut short (it does not end with MCAP's closing magic): a recording that did not \
             finish; `mcap recover` (the MCAP CLI) rebuilds its readable part"
                .into(),
        ));
    }
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| file(format!("not an MCAP file: {e}")))?;
    // the channels checked, so that a message costs no more than its decoding
    let mut checked: std::collections::BTreeSet<u16> = std::collections::BTreeSet::new();
    // per topic: the last message's names, their columns in the stream, its positions
    #[derive(Default)]
    struct Buffers {
        names: Vec<String>,
        columns: Vec<usize>,
        positions: Vec<f64>,
    }
    let mut bufs = (Buffers::default(), Buffers::default());
    for m in stream {
        let m = m.map_err(|e| file(format!("a corrupt record: {e}")))?;
        let topic = m.channel.topic.as_str();
        let which = if topic == topics.0 {
            0
        } else if topic == topics.1 {
            1
        } else {
            if !seen.contains_key(topic) {
                seen.insert(topic.to_string(), m.channel.schema.as_ref().map_or(String::new(), |s| s.name.clone()));
            }
            continue;
        };
        if checked.insert(m.channel.id) {
            let schema = m.channel.schema.as_ref().map_or(String::new(), |s| s.name.clone());
            seen.insert(topic.to_string(), schema.clone());
            if schema != "sensor_msgs/msg/JointState" || m.channel.message_encoding != "cdr" {
                return Err(StreamError::Topic {
                    path: path.to_path_buf(),
                    topic: topic.into(),
                    message: format!(
                        "holds `{schema}` in `{}`, not sensor_msgs/msg/JointState in CDR",
                        m.channel.message_encoding
                    ),
                });
            }
        }
        let (s, map, buf) =
            if which == 0 { (&mut out.0, maps.0, &mut bufs.0) } else { (&mut out.1, maps.1, &mut bufs.1) };
        let (stamp_s, changed) = cdr::decode_joint_state_into(&m.data, &mut buf.names, &mut buf.positions)
            .map_err(|e| file(format!("topic `{topic}`, message {}: {e}", m.sequence)))?;
        if changed || buf.columns.len() != buf.names.len() {
            buf.columns = s.columns_of(&map_names(&buf.names, map));
        }
        s.push_columns(stamp_s, &buf.columns, &buf.positions)?;
    }
    Ok(())
}

/// Reads a timestamped CSV log: a time column (s) and `a.<joint>` / `b.<joint>` columns (after
/// `maps`); a row gives a robot a sample where its columns are filled (all empty: no sample of
/// that robot at that time, as in a merged export of two controllers); `deg` reads revolute columns in degrees (and
/// prismatic in mm) as the models' joints say.
pub fn read_log(
    path: &Path,
    time_column: &str,
    maps: (&BTreeMap<String, String>, &BTreeMap<String, String>),
    units_deg: Option<(&RobotModel, &RobotModel)>,
) -> Result<(Stream, Stream), StreamError> {
    let t = crate::data::read_csv(path)
        .map_err(|e| StreamError::File { path: path.to_path_buf(), message: e.to_string() })?;
    let tcol = t.header.iter().position(|h| h == time_column).ok_or_else(|| StreamError::File {
        path: path.to_path_buf(),
        message: format!("no time column `{time_column}` (the header has {})", t.header.join(", ")),
    })?;
    let mut cols: [Vec<(usize, String)>; 2] = [Vec::new(), Vec::new()];
    for (i, h) in t.header.iter().enumerate() {
        for (k, prefix) in ["a.", "b."].iter().enumerate() {
            if let Some(name) = h.strip_prefix(prefix) {
                let m = if k == 0 { maps.0 } else { maps.1 };
                cols[k].push((i, m.get(name).cloned().unwrap_or_else(|| name.to_string())));
            }
        }
    }
    let scale = |k: usize, name: &str| -> f64 {
        let Some(models) = units_deg else { return 1.0 };
        let m = if k == 0 { models.0 } else { models.1 };
        match m.chain.joints().iter().find(|j| j.name == name) {
            Some(j) if j.kind == JointKind::Prismatic => 1e-3,
            Some(_) => 1f64.to_radians(),
            None => 1.0,
        }
    };
    let mut out = (
        Stream { source: path.display().to_string(), ..Default::default() },
        Stream { source: path.display().to_string(), ..Default::default() },
    );
    for row in &t.rows {
        let time =
            t.number(row, tcol).map_err(|e| StreamError::File { path: path.to_path_buf(), message: e.to_string() })?;
        for (k, cols_k) in cols.iter().enumerate() {
            // a merged export of two controllers: a row carries one robot's sample, the other's
            // columns empty
            let empty = cols_k.iter().filter(|(c, _)| row.fields[*c].is_empty()).count();
            if empty == cols_k.len() {
                continue;
            }
            let names: Vec<String> = cols_k.iter().map(|(_, n)| n.clone()).collect();
            let values = cols_k
                .iter()
                .map(|(c, n)| t.number(row, *c).map(|v| v * scale(k, n)))
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|e| StreamError::File { path: path.to_path_buf(), message: e.to_string() })?;
            let s = if k == 0 { &mut out.0 } else { &mut out.1 };
            s.push(time, &names, &values).map_err(|e| match e {
                StreamError::TimeBackwards { t_s, previous_s, .. } => StreamError::File {
                    path: PathBuf::from(format!("{}:{}", path.display(), row.line)),
                    message: format!("time goes backwards ({t_s} s after {previous_s} s)"),
                },
                e => e,
            })?;
        }
    }
    Ok(out)
}

/// Writes both robots' joint states as a ROS 2 bag (MCAP, `sensor_msgs/msg/JointState` in
/// CDR): `samples` are (time ns, robot 0 or 1, names, positions), in time order; and
/// `static_frames` (parent, child, `parent_from_child`) once on `/tf_static` at time 0.
pub fn write_bag(
    path: &Path,
    topics: (&str, &str),
    samples: &[(u64, usize, Vec<String>, Vec<f64>)],
    static_frames: &[(String, String, nalgebra::Isometry3<f64>)],
) -> Result<(), crate::output::OutputError> {
    let fail = |m: String| crate::output::OutputError::Content { path: path.to_path_buf(), line: None, message: m };
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::Writer::new(&mut buf).map_err(|e| fail(e.to_string()))?;
        let schema = w
            .add_schema("sensor_msgs/msg/JointState", "ros2msg", cdr::JOINT_STATE_SCHEMA.as_bytes())
            .map_err(|e| fail(e.to_string()))?;
        let mut ids = Vec::new();
        for t in [topics.0, topics.1] {
            ids.push(w.add_channel(schema, t, "cdr", &BTreeMap::new()).map_err(|e| fail(e.to_string()))?);
        }
        if !static_frames.is_empty() {
            let tf = w
                .add_schema("tf2_msgs/msg/TFMessage", "ros2msg", cdr::TF_MESSAGE_SCHEMA.as_bytes())
                .map_err(|e| fail(e.to_string()))?;
            // latched, as a static transform publisher offers it
            let qos = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n  avoid_ros_namespace_conventions: false\n";
            let meta = BTreeMap::from([("offered_qos_profiles".to_string(), qos.to_string())]);
            let channel = w.add_channel(tf, "/tf_static", "cdr", &meta).map_err(|e| fail(e.to_string()))?;
            let transforms: Vec<(String, String, [f64; 3], [f64; 4])> = static_frames
                .iter()
                .map(|(p, c, x)| {
                    let q = crate::calib::forms::quaternion_wxyz(x);
                    (p.clone(), c.clone(), crate::calib::forms::translation_m(x), [q[1], q[2], q[3], q[0]])
                })
                .collect();
            let header =
                mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 0, publish_time: 0 };
            w.write_to_known_channel(&header, &cdr::encode_tf_message(0, &transforms))
                .map_err(|e| fail(e.to_string()))?;
        }
        for (seq, (t_ns, robot, names, q)) in samples.iter().enumerate() {
            let data = cdr::encode_joint_state(*t_ns, "", names, q);
            let header = mcap::records::MessageHeader {
                channel_id: ids[*robot],
                sequence: seq as u32,
                log_time: *t_ns,
                publish_time: *t_ns,
            };
            w.write_to_known_channel(&header, &data).map_err(|e| fail(e.to_string()))?;
        }
        w.finish().map_err(|e| fail(e.to_string()))?;
    }
    crate::output::write_atomic(path, buf.into_inner())
}
