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
    }
}
