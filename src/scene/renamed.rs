//! Keys renamed to carry their units. A file written with a former name still loads (the
//! file struct reads it as an alias) and says so in a note; `--set`, a campaign's sweeps and
//! every error's line find a key by either name.

/// (former dotted key, current dotted key).
pub const RENAMED_KEYS: &[(&str, &str)] = &[
    ("controller.arm_stiffness", "controller.arm_stiffness_nm_per_rad"),
    ("controller.arm_damping", "controller.arm_damping_nms_per_rad"),
    ("controller.finger_stiffness", "controller.finger_stiffness_n_per_m"),
    ("controller.finger_damping", "controller.finger_damping_ns_per_m"),
    ("controller.finger_sync_stiffness", "controller.finger_sync_stiffness_n_per_m"),
    ("controller.finger_sync_damping", "controller.finger_sync_damping_ns_per_m"),
    ("motion.settle_threshold", "motion.settle_threshold_m"),
    ("sensors.joint_stiffness", "sensors.joint_stiffness_nm_per_rad"),
];

/// The other name of a renamed dotted key (the current one for a former one and back).
pub(crate) fn other_name(dotted: &str) -> Option<&'static str> {
    RENAMED_KEYS.iter().find_map(|&(old, new)| match dotted {
        d if d == old => Some(new),
        d if d == new => Some(old),
        _ => None,
    })
}

/// A dotted key by its current name.
pub(crate) fn current_name(dotted: &str) -> &str {
    RENAMED_KEYS.iter().find(|(old, _)| *old == dotted).map_or(dotted, |(_, new)| new)
}

/// One note for each former name the parsed file uses.
pub(crate) fn former_names_used(doc: &toml::Table) -> Vec<String> {
    RENAMED_KEYS
        .iter()
        .filter(|(old, _)| {
            let mut parts = old.split('.');
            let (Some(table), Some(key)) = (parts.next(), parts.next()) else { return false };
            doc.get(table).and_then(|t| t.as_table()).is_some_and(|t| t.contains_key(key))
        })
        .map(|(old, new)| format!("`{old}` is now `{new}` (read under its former name; rename it in the file)"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_map_both_ways() {
        assert_eq!(other_name("controller.arm_stiffness"), Some("controller.arm_stiffness_nm_per_rad"));
        assert_eq!(other_name("controller.arm_stiffness_nm_per_rad"), Some("controller.arm_stiffness"));
        assert_eq!(other_name("controller.grip_force_n"), None);
        assert_eq!(current_name("motion.settle_threshold"), "motion.settle_threshold_m");
        assert_eq!(current_name("motion.settle_window_s"), "motion.settle_window_s");
        let doc: toml::Table = toml::from_str("[motion]\nsettle_threshold = 1e-5\n[sensors]\nx = 1").unwrap();
        assert_eq!(former_names_used(&doc).len(), 1);
        assert!(former_names_used(&doc)[0].contains("`motion.settle_threshold_m`"));
    }
}
