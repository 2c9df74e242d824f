//! The terminal report.

use std::fmt::Write as _;

use nalgebra::Isometry3;

use crate::calib::{Calibration, forms};

/// The transform `parent_from_child` in every controller form, one per line, indented by `indent`.
pub fn format_transform(x: &Isometry3<f64>, parent: &str, child: &str, indent: &str) -> String {
    let mut s = String::new();
    let m = forms::matrix_rows(x);
    let _ = writeln!(s, "{indent}matrix (m):");
    for row in m {
        let _ = writeln!(s, "{indent}  [{:>11.7} {:>11.7} {:>11.7} {:>11.6}]", row[0], row[1], row[2], row[3]);
    }
    let t = forms::translation_m(x);
    let q = forms::quaternion_wxyz(x);
    let rpy = forms::rpy_rad(x);
    let _ = writeln!(s, "{indent}xyz (m):              {:.6} {:.6} {:.6}", t[0], t[1], t[2]);
    let _ = writeln!(s, "{indent}quaternion (w x y z): {:.9} {:.9} {:.9} {:.9}", q[0], q[1], q[2], q[3]);
    let _ = writeln!(
        s,
        "{indent}rpy (deg):            {:.5} {:.5} {:.5}",
        rpy[0].to_degrees(),
        rpy[1].to_degrees(),
        rpy[2].to_degrees()
    );
    let _ = writeln!(
        s,
        "{indent}ROS:  static_transform_publisher {:.6} {:.6} {:.6} {:.9} {:.9} {:.9} {parent} {child}",
        t[0], t[1], t[2], rpy[2], rpy[1], rpy[0]
    );
    let a = forms::abb(x);
    let _ = writeln!(
        s,
        "{indent}ABB:  [[{:.3},{:.3},{:.3}],[{:.9},{:.9},{:.9},{:.9}]]",
        a.trans_mm[0], a.trans_mm[1], a.trans_mm[2], a.rot[0], a.rot[1], a.rot[2], a.rot[3]
    );
    let k = forms::kuka(x);
    let _ =
        writeln!(s, "{indent}KUKA: {{X {:.3},Y {:.3},Z {:.3},A {:.5},B {:.5},C {:.5}}}", k.x, k.y, k.z, k.a, k.b, k.c);
    s
}

/// The full report of one calibration.
pub fn text_report(c: &Calibration) -> String {
    let mut s = String::new();
    let u = &c.uncertainty;
    let _ = writeln!(s, "method: {}   clasps: {}   iterations: {}", c.method, c.clasp_ids.len(), c.iterations);
    let _ = writeln!(s, "base_a_from_base_b:");
    s.push_str(&format_transform(&c.base_a_from_base_b, "base_a", "base_b", "  "));
    let _ = writeln!(s, "residuals (mm):");
    let _ =
        writeln!(s, "  {:<10} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7}", "clasp", "x", "y", "z", "|r|", "|r|/s", "weight");
    for (i, r) in c.residuals_m.iter().enumerate() {
        let flag = if c.outliers.contains(&i) { "  OUTLIER" } else { "" };
        let _ = writeln!(
            s,
            "  {:<10} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>7.2} {:>7.3}{flag}",
            c.clasp_ids[i],
            r.x * 1e3,
            r.y * 1e3,
            r.z * 1e3,
            r.norm() * 1e3,
            c.normalized_residuals[i],
            c.weights[i]
        );
    }
    let _ = writeln!(
        s,
        "  rms {:.4} mm, max {:.4} mm, largest normalised residual: clasp {}",
        c.rms_residual_m() * 1e3,
        c.max_residual_m() * 1e3,
        c.clasp_ids[c.worst_clasp()]
    );
    let outliers: Vec<&str> = c.outliers.iter().map(|&i| c.clasp_ids[i].as_str()).collect();
    let _ = writeln!(s, "  outliers: {}", if outliers.is_empty() { "none".to_string() } else { outliers.join(", ") });
    let src = match (u.sigma_estimated, u.model_error.is_some()) {
        (true, true) => "estimated from the residuals less the kinematic prior's expected share",
        (true, false) => "estimated from residuals",
        (false, _) => "given",
    };
    let _ = writeln!(s, "uncertainty (1 sigma; point noise {:.4} mm per axis, {src}):", u.sigma_point_m * 1e3);
    let r = u.rotation_deg_1sigma();
    let t = u.translation_mm_1sigma();
    let cr = u.crb_rotation_deg_1sigma();
    let ct = u.crb_translation_mm_1sigma();
    let _ = writeln!(s, "  rotation (deg)    about x {:.5}  y {:.5}  z {:.5}", r[0], r[1], r[2]);
    let _ = writeln!(s, "  translation (mm)  along x {:.4}  y {:.4}  z {:.4}", t[0], t[1], t[2]);
    if let Some((mr, mt)) = u.model_error_1sigma() {
        let _ = writeln!(
            s,
            "  of which the kinematic prior: rot {:.5} {:.5} {:.5} deg, trans {:.4} {:.4} {:.4} mm",
            mr[0], mr[1], mr[2], mt[0], mt[1], mt[2]
        );
    }
    let _ = writeln!(
        s,
        "  Cramér–Rao bound  rot {:.5} {:.5} {:.5} deg, trans {:.4} {:.4} {:.4} mm (clasp noise only)",
        cr[0], cr[1], cr[2], ct[0], ct[1], ct[2]
    );
    let _ = writeln!(s, "  method / bound (rotation, rms over axes, noise part): {:.3}", u.rotation_efficiency_ratio());
    let sv = c.conditioning.singular_values_m;
    let _ = writeln!(
        s,
        "conditioning: spread {:.4} {:.4} {:.4} m, condition number {:.2}",
        sv[0], sv[1], sv[2], c.conditioning.condition_number
    );
    for w in &c.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}
