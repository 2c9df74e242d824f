//! A pair of a cell as the testbed runs it: a two-robot scene.

use nalgebra::Point3;

use super::{Cell, locate_cell};
use crate::scene::SceneError;

/// The keys a cell's robot table has that a two-robot scene's does not.
const CELL_ROBOT_KEYS: [&str; 3] = ["probe_tip", "gripper_tip", "probe_tcp_error_mm"];

/// The testbed's two-robot scene of pair `k` of a cell file: the probe robot as `a` (its
/// `probe_tip`, its `probe_tcp_error_mm`), the gripper robot as `b` (its `gripper_tip`), every
/// other robot as a bystander standing at its home, the pair's `count` and box as the clasps,
/// the seed moved by the pair's index; every other table as the cell file states it. An
/// error names the cell file's key and line.
pub fn pair_scene(cell: &Cell, k: usize) -> Result<crate::scene::Scene, SceneError> {
    let (path, text, source) = (&cell.path, cell.text.as_str(), cell.source.as_str());
    let err = |field: &str, message: String| SceneError {
        path: path.clone(),
        line: locate_cell(source, field),
        field: field.into(),
        message,
    };
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| err("(cell)", e.message().trim().to_string()))?;
    let doc_pairs: Vec<toml::Value> =
        doc.get("clasps").and_then(|c| c.get("pairs")).and_then(|p| p.as_array()).cloned().unwrap_or_default();
    let pair = &cell.pairs[k];
    let (gripper, probe) = (&cell.robots[pair.gripper].name, &cell.robots[pair.probe].name);
    let pf = |key: &str| format!("clasps.pairs[{k}].{key}");
    let (Some(count), Some((lo, hi))) = (pair.count, pair.clasp_box) else {
        return Err(err(
            &pf("count"),
            format!("pair {gripper}/{probe}: the testbed needs its `count`, `box_min_m` and `box_max_m`"),
        ));
    };
    let robots = doc.remove("robots").and_then(|r| r.as_table().cloned()).unwrap_or_default();
    let table = |name: &str, tip_key: &str, error_key: Option<&str>| -> toml::Table {
        let mut t = robots.get(name).and_then(|r| r.as_table().cloned()).unwrap_or_default();
        let tip =
            t.get(tip_key).cloned().or_else(|| t.get("probe_tip").cloned()).or_else(|| t.get("gripper_tip").cloned());
        let tcp_error = error_key.and_then(|e| t.get(e).cloned());
        for key in CELL_ROBOT_KEYS {
            t.remove(key);
        }
        if let Some(tip) = tip {
            t.insert("tcp_link".into(), tip);
        }
        if let Some(e) = tcp_error {
            t.insert("tcp_error_mm".into(), e);
        }
        t
    };
    let mut two = toml::Table::new();
    two.insert("a".into(), toml::Value::Table(table(probe, "probe_tip", Some("probe_tcp_error_mm"))));
    two.insert("b".into(), toml::Value::Table(table(gripper, "gripper_tip", None)));
    doc.insert("robots".into(), toml::Value::Table(two));
    let mut bystanders = toml::Table::new();
    for (r, robot) in cell.robots.iter().enumerate() {
        if r != pair.gripper && r != pair.probe {
            bystanders.insert(robot.name.clone(), toml::Value::Table(table(&robot.name, "probe_tip", None)));
        }
    }
    doc.insert("bystanders".into(), toml::Value::Table(bystanders));
    doc.remove("cell");
    let clasps = doc.entry("clasps").or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(c) = clasps.as_table_mut() {
        c.remove("pairs");
        c.insert("count".into(), toml::Value::Integer(count as i64));
        let arr = |p: Point3<f64>| toml::Value::Array(vec![p.x.into(), p.y.into(), p.z.into()]);
        c.insert("box_min_m".into(), arr(lo));
        c.insert("box_max_m".into(), arr(hi));
        // the pair's own plan settings, as written (the scene's checks judge them)
        let written = doc_pairs.get(k).and_then(|p| p.as_table());
        for key in ["plan", "plan_candidates"] {
            if let Some(v) = written.and_then(|p| p.get(key)) {
                c.insert(key.into(), v.clone());
            }
        }
    }
    let name = doc.get("name").and_then(|n| n.as_str()).unwrap_or("cell").to_string();
    doc.insert("name".into(), toml::Value::String(format!("{name}-{gripper}-{probe}")));
    if let Some(seed) = doc.get("seed").and_then(|s| s.as_integer()) {
        doc.insert("seed".into(), toml::Value::Integer(seed.wrapping_add(k as i64)));
    }
    let merged = toml::to_string(&doc).map_err(|e| err("(cell)", e.to_string()))?;
    // the pair scene's keys as the cell file names them (its errors, now and later, point there)
    let field_map: Vec<(String, String)> = vec![
        ("robots.a.tcp_link".into(), format!("robots.{probe}.probe_tip")),
        ("robots.a.tcp_error_mm".into(), format!("robots.{probe}.probe_tcp_error_mm")),
        ("robots.b.tcp_link".into(), format!("robots.{gripper}.gripper_tip")),
        ("robots.a.".into(), format!("robots.{probe}.")),
        ("robots.b.".into(), format!("robots.{gripper}.")),
        ("bystanders.".into(), "robots.".into()),
        ("clasps.count".into(), pf("count")),
        ("clasps.box_min_m".into(), pf("box_min_m")),
        ("clasps.box_max_m".into(), pf("box_max_m")),
    ];
    // a pair's own plan keys are named at the pair
    let mut field_map = field_map;
    for key in ["plan_candidates", "plan"] {
        if doc_pairs.get(k).and_then(|p| p.get(key)).is_some() {
            field_map.insert(0, (format!("clasps.{key}"), pf(key)));
        }
    }
    let relocate = |mut e: SceneError| {
        if let Some((from, to)) = field_map.iter().find(|(from, _)| e.field.starts_with(from.as_str())) {
            e.field = format!("{to}{}", &e.field[from.len()..]);
        }
        e.line = locate_cell(source, &e.field);
        e.message = format!("{} (pair {gripper}/{probe})", e.message);
        e
    };
    let mut scene = crate::scene::parse_scene(&merged, path).map_err(relocate)?;
    if let Some(seed) = cell.seed {
        scene.seed = seed.wrapping_add(k as u64);
    }
    scene.text = source.to_string();
    scene.field_map = field_map;
    Ok(scene)
}
