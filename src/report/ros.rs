//! The calibration in the forms ROS cells load: a ROS 2 launch file with the static transform,
//! a fixed URDF joint between the two base links, and a YAML record with its 1-sigma. Every
//! form states its frames and direction: the pose of `child` (robot B's base) in `parent`
//! (robot A's base), i.e. `base_a_from_base_b`, which maps a point in B's base into A's.

use nalgebra::Isometry3;

use crate::calib::forms;

/// Frames of the emitted forms.
#[derive(Debug, Clone)]
pub struct Frames {
    /// Robot A's base frame (the parent).
    pub parent: String,
    /// Robot B's base frame (the child).
    pub child: String,
}

fn header(x: &Isometry3<f64>, f: &Frames, comment: &str) -> String {
    let t = forms::translation_m(x);
    format!(
        "{comment} handclasp calibration: the pose of `{c}` (robot B's base) in `{p}` (robot A's base),\n\
         {comment} base_a_from_base_b: a point in {c} maps into {p} by it. xyz {:.6} {:.6} {:.6} m.\n",
        t[0],
        t[1],
        t[2],
        c = f.child,
        p = f.parent
    )
}

/// A ROS 2 launch file (Python) starting `tf2_ros static_transform_publisher` with the
/// transform as named arguments (translation and quaternion: no Euler convention to confuse).
pub fn ros2_launch(x: &Isometry3<f64>, f: &Frames) -> String {
    let t = forms::translation_m(x);
    let q = forms::quaternion_wxyz(x);
    format!(
        "{}\nfrom launch import LaunchDescription\nfrom launch_ros.actions import Node\n\n\n\
         def generate_launch_description():\n    return LaunchDescription([\n        Node(\n            \
         package=\"tf2_ros\",\n            executable=\"static_transform_publisher\",\n            \
         name=\"handclasp_{p}_to_{c}\",\n            arguments=[\n                \
         \"--x\", \"{:.9}\", \"--y\", \"{:.9}\", \"--z\", \"{:.9}\",\n                \
         \"--qx\", \"{:.12}\", \"--qy\", \"{:.12}\", \"--qz\", \"{:.12}\", \"--qw\", \"{:.12}\",\n                \
         \"--frame-id\", \"{p}\", \"--child-frame-id\", \"{c}\",\n            ],\n        ),\n    ])\n",
        header(x, f, "#"),
        t[0],
        t[1],
        t[2],
        q[1],
        q[2],
        q[3],
        q[0],
        p = f.parent,
        c = f.child
    )
}

/// A fixed URDF joint between the two base links, for a cell URDF (origin `xyz` in m, `rpy` in
/// rad as URDF reads it: `R = Rz(yaw) Ry(pitch) Rx(roll)`, fixed axes).
pub fn urdf_joint(x: &Isometry3<f64>, f: &Frames) -> String {
    let t = forms::translation_m(x);
    let r = forms::rpy_rad(x);
    let head: String = header(x, f, "").lines().map(|l| format!("<!--{l} -->\n")).collect();
    format!(
        "{head}<joint name=\"{p}_to_{c}\" type=\"fixed\">\n  <parent link=\"{p}\"/>\n  <child link=\"{c}\"/>\n  \
         <origin xyz=\"{:.9} {:.9} {:.9}\" rpy=\"{:.12} {:.12} {:.12}\"/>\n</joint>\n",
        t[0],
        t[1],
        t[2],
        r[0],
        r[1],
        r[2],
        p = f.parent,
        c = f.child
    )
}

/// A YAML record: frames, translation, quaternion (xyzw, as ROS orders it), roll-pitch-yaw
/// and the 1-sigma per axis.
pub fn yaml(x: &Isometry3<f64>, f: &Frames, sigma_translation_mm: [f64; 3], sigma_rotation_deg: [f64; 3]) -> String {
    let t = forms::translation_m(x);
    let q = forms::quaternion_wxyz(x);
    let r = forms::rpy_rad(x);
    format!(
        "{}parent_frame: {p}\nchild_frame: {c}\ntranslation_m: {{x: {:.9}, y: {:.9}, z: {:.9}}}\n\
         rotation_quaternion: {{x: {:.12}, y: {:.12}, z: {:.12}, w: {:.12}}}\n\
         # R = Rz(yaw) Ry(pitch) Rx(roll), fixed axes (the URDF and ROS convention)\n\
         rotation_rpy_rad: {{roll: {:.12}, pitch: {:.12}, yaw: {:.12}}}\n\
         sigma_1:\n  translation_mm: [{:.4}, {:.4}, {:.4}]\n  rotation_deg: [{:.5}, {:.5}, {:.5}]\n",
        header(x, f, "#"),
        t[0],
        t[1],
        t[2],
        q[1],
        q[2],
        q[3],
        q[0],
        r[0],
        r[1],
        r[2],
        sigma_translation_mm[0],
        sigma_translation_mm[1],
        sigma_translation_mm[2],
        sigma_rotation_deg[0],
        sigma_rotation_deg[1],
        sigma_rotation_deg[2],
        p = f.parent,
        c = f.child
    )
}
