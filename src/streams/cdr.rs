//! `sensor_msgs/msg/JointState` in ROS 2's CDR (little-endian XCDR1, as rosbag2 stores it):
//! a 4-byte encapsulation header, then the fields aligned to their size from the end of that
//! header. Only what a joint log needs: the stamp, the names and the positions.

/// The `ros2msg` schema text of `sensor_msgs/msg/JointState`, with its dependencies, as the
/// ROS 2 tooling writes it into a bag.
pub const JOINT_STATE_SCHEMA: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

/// One decoded joint state.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// Header stamp (s).
    pub stamp_s: f64,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (rad or m), one per name.
    pub position: Vec<f64>,
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl Reader<'_> {
    fn align(&mut self, n: usize) {
        // alignment counts from the end of the 4-byte encapsulation header
        let off = self.pos - 4;
        self.pos += (n - off % n) % n;
    }
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.data.len()).ok_or("the message ends early")?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.align(4);
        let b: [u8; 4] = self.take(4)?.try_into().map_err(|_| "short")?;
        Ok(if self.little { u32::from_le_bytes(b) } else { u32::from_be_bytes(b) })
    }
    fn f64(&mut self) -> Result<f64, String> {
        self.align(8);
        let b: [u8; 8] = self.take(8)?.try_into().map_err(|_| "short")?;
        Ok(if self.little { f64::from_le_bytes(b) } else { f64::from_be_bytes(b) })
    }
    fn str(&mut self) -> Result<&str, String> {
        let n = self.u32()? as usize;
        let bytes = self.take(n)?;
        let text = bytes.strip_suffix(&[0]).unwrap_or(bytes);
        std::str::from_utf8(text).map_err(|_| "a string is not UTF-8".to_string())
    }
    fn count(&mut self, what: &str) -> Result<usize, String> {
        let n = self.u32()? as usize;
        // each element takes at least 4 bytes: a count beyond the message is corrupt
        if n > self.data.len() {
            return Err(format!("{what}: a count of {n} in a message of {} bytes", self.data.len()));
        }
        Ok(n)
    }
}

/// Decodes a CDR-encoded `sensor_msgs/msg/JointState` into reused buffers: `names` keeps its
/// strings where the message repeats them (a driver sends the same names in every message), so
/// a long bag costs no allocation per message. Returns the stamp (s) and whether the names
/// changed.
pub fn decode_joint_state_into(
    data: &[u8],
    names: &mut Vec<String>,
    positions: &mut Vec<f64>,
) -> Result<(f64, bool), String> {
    if data.len() < 4 {
        return Err("shorter than the CDR header".into());
    }
    let little = match data[1] {
        0x01 | 0x03 => true,
        0x00 | 0x02 => false,
        k => return Err(format!("unknown CDR encapsulation kind {k:#04x}")),
    };
    let mut r = Reader { data, pos: 4, little };
    let sec = r.u32()? as i32;
    let nanosec = r.u32()?;
    r.str()?;
    let n = r.count("name")?;
    let mut changed = n != names.len();
    names.truncate(n);
    for i in 0..n {
        let s = r.str()?;
        if i >= names.len() {
            names.push(s.to_string());
            changed = true;
        } else if names[i] != s {
            names[i] = s.to_string();
            changed = true;
        }
    }
    let n = r.count("position")?;
    positions.clear();
    for _ in 0..n {
        positions.push(r.f64()?);
    }
    if positions.len() != names.len() {
        return Err(format!("{} names but {} positions", names.len(), positions.len()));
    }
    Ok((f64::from(sec) + f64::from(nanosec) * 1e-9, changed))
}

/// Decodes a CDR-encoded `sensor_msgs/msg/JointState`.
pub fn decode_joint_state(data: &[u8]) -> Result<JointState, String> {
    let (mut name, mut position) = (Vec::new(), Vec::new());
    let (stamp_s, _) = decode_joint_state_into(data, &mut name, &mut position)?;
    Ok(JointState { stamp_s, name, position })
}

/// Encodes a `sensor_msgs/msg/JointState` as little-endian CDR (velocity and effort empty).
pub fn encode_joint_state(stamp_ns: u64, frame_id: &str, name: &[String], position: &[f64]) -> Vec<u8> {
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    let align = |out: &mut Vec<u8>, n: usize| {
        while !(out.len() - 4).is_multiple_of(n) {
            out.push(0);
        }
    };
    let u32_ = |out: &mut Vec<u8>, v: u32| {
        align(out, 4);
        out.extend_from_slice(&v.to_le_bytes());
    };
    let string = |out: &mut Vec<u8>, s: &str| {
        u32_(out, s.len() as u32 + 1);
        out.extend_from_slice(s.as_bytes());
        out.push(0);
    };
    u32_(&mut out, (stamp_ns / 1_000_000_000) as u32);
    u32_(&mut out, (stamp_ns % 1_000_000_000) as u32);
    string(&mut out, frame_id);
    u32_(&mut out, name.len() as u32);
    for n in name {
        string(&mut out, n);
    }
    u32_(&mut out, position.len() as u32);
    for p in position {
        align(&mut out, 8);
        out.extend_from_slice(&p.to_le_bytes());
    }
    u32_(&mut out, 0); // velocity
    u32_(&mut out, 0); // effort
    out
}

/// The `ros2msg` schema text of `tf2_msgs/msg/TFMessage`, with its dependencies.
pub const TF_MESSAGE_SCHEMA: &str = "geometry_msgs/TransformStamped[] transforms\n================================================================================\nMSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n================================================================================\nMSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n================================================================================\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n================================================================================\nMSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

/// Encodes a `tf2_msgs/msg/TFMessage` as little-endian CDR: `(parent, child, xyz, quaternion
/// xyzw)` per transform, all stamped `stamp_ns`.
pub fn encode_tf_message(stamp_ns: u64, transforms: &[(String, String, [f64; 3], [f64; 4])]) -> Vec<u8> {
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    fn align(out: &mut Vec<u8>, n: usize) {
        while !(out.len() - 4).is_multiple_of(n) {
            out.push(0);
        }
    }
    fn u32_(out: &mut Vec<u8>, v: u32) {
        align(out, 4);
        out.extend_from_slice(&v.to_le_bytes());
    }
    fn string(out: &mut Vec<u8>, s: &str) {
        u32_(out, s.len() as u32 + 1);
        out.extend_from_slice(s.as_bytes());
        out.push(0);
    }
    fn f64_(out: &mut Vec<u8>, v: f64) {
        align(out, 8);
        out.extend_from_slice(&v.to_le_bytes());
    }
    u32_(&mut out, transforms.len() as u32);
    for (parent, child, t, q) in transforms {
        u32_(&mut out, (stamp_ns / 1_000_000_000) as u32);
        u32_(&mut out, (stamp_ns % 1_000_000_000) as u32);
        string(&mut out, parent);
        string(&mut out, child);
        for v in t.iter().chain(q) {
            f64_(&mut out, *v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_joint_state_round_trips_and_a_cut_one_is_refused() {
        let names = vec!["j1".to_string(), "joint_two".to_string()];
        let data = encode_joint_state(12_500_000_001, "base", &names, &[0.25, -1.5]);
        let s = decode_joint_state(&data).unwrap();
        assert_eq!(s.name, names);
        assert_eq!(s.position, vec![0.25, -1.5]);
        assert!((s.stamp_s - 12.500_000_001).abs() < 1e-9);
        assert!(decode_joint_state(&data[..data.len() - 20]).is_err());
    }
}
