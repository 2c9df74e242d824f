//! What a person or a program reads of an identification: the per-joint table (degrees per
//! joint, as a pendant shows them), the parameters held and why, and the JSON block.

use std::fmt::Write as _;

use serde::Serialize;

use crate::calib::{Identification, ParamEstimate, ParamKind, Side};
use crate::kinematics::{Chain, JointKind};

/// One joint's zero offset in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct JointOffsetJson {
    /// URDF joint name.
    pub name: String,
    /// Encoder reading minus true joint value (rad, or m for a prismatic joint); 0 when held.
    pub zero_offset_rad: f64,
    /// Its 1-sigma; null when held or not asked for.
    pub zero_offset_rad_1sigma: Option<f64>,
    /// Whether the clasps determine it (false: held at zero, see `unidentifiable`).
    pub identifiable: bool,
}

/// One joint origin's length correction in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct LinkLengthJson {
    /// URDF joint name (the origin lengthened is this joint's).
    pub name: String,
    /// Lengthening along the origin (m); 0 when held.
    pub correction_m: f64,
    /// Its 1-sigma; null when held.
    pub correction_m_1sigma: Option<f64>,
    /// Whether the clasps determine it.
    pub identifiable: bool,
}

/// One joint's compliance in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct JointComplianceJson {
    /// URDF joint name.
    pub name: String,
    /// Encoder minus link value per unit of holding torque (rad per N m); 0 when held.
    pub compliance_rad_per_nm: f64,
    /// Its 1-sigma; null when held.
    pub compliance_rad_per_nm_1sigma: Option<f64>,
    /// Whether the clasps determine it.
    pub identifiable: bool,
}

/// One robot's identified parameters.
#[derive(Debug, Clone, Serialize)]
pub struct RobotParamsJson {
    /// Zero offsets, one per actuated joint (all held at zero when offsets were not asked for).
    pub joints: Vec<JointOffsetJson>,
    /// Link-length corrections of the joint origins that have a length (empty when not asked for).
    pub link_length_m: Vec<LinkLengthJson>,
    /// Joint compliances (empty when not asked for).
    pub joint_compliance: Vec<JointComplianceJson>,
}

/// A held parameter.
#[derive(Debug, Clone, Serialize)]
pub struct UnidentifiableJson {
    /// The parameters (one per entry here).
    pub parameters: Vec<String>,
    /// Why, in words.
    pub reason: String,
    /// Whether no clasp set in this workspace could determine it.
    pub structural: bool,
    /// Base rotation (rad) and translation (m) increments the estimate absorbs per unit of it.
    pub absorbed_by_base_per_unit: [f64; 6],
}

/// The `identified` block of the calibration JSON.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifiedJson {
    /// The parameter set asked for (`joint-offsets`, `joint-offsets,link-lengths`, `none`).
    pub parameters: String,
    /// Robot A.
    pub a: RobotParamsJson,
    /// Robot B.
    pub b: RobotParamsJson,
    /// Singular values of the identification Jacobian (unit-norm columns), largest first.
    pub singular_values: Vec<f64>,
    /// Parameters held at zero.
    pub unidentifiable: Vec<UnidentifiableJson>,
    /// Clasps needed at least for the determinable parameters.
    pub min_clasps: usize,
    /// The kinematic prior of the model-error term: (zero offset rad, link length m) 1-sigma.
    pub kinematic_prior: Option<[f64; 2]>,
    /// The residual test, when run (base only, without a prior).
    pub residual_test: Option<serde_json::Value>,
}

fn robot_json(id: &Identification, side: Side, chain: &Chain) -> RobotParamsJson {
    let of = |kind: ParamKind, j: usize| -> Option<&ParamEstimate> {
        id.params.iter().find(|p| p.param.side == side && p.param.kind == kind && p.param.joint == j)
    };
    let joints = chain
        .joints()
        .iter()
        .enumerate()
        .map(|(j, cj)| {
            let p = of(ParamKind::ZeroOffset, j);
            JointOffsetJson {
                name: cj.name.clone(),
                zero_offset_rad: p.map_or(0.0, |p| p.value),
                zero_offset_rad_1sigma: p.and_then(|p| p.sigma),
                identifiable: p.is_some_and(|p| p.identifiable),
            }
        })
        .collect();
    let link_length_m = (0..chain.dof())
        .filter_map(|j| of(ParamKind::LinkLength, j))
        .map(|p| LinkLengthJson {
            name: p.joint_name.clone(),
            correction_m: p.value,
            correction_m_1sigma: p.sigma,
            identifiable: p.identifiable,
        })
        .collect();
    let joint_compliance = (0..chain.dof())
        .filter_map(|j| of(ParamKind::Compliance, j))
        .map(|p| JointComplianceJson {
            name: p.joint_name.clone(),
            compliance_rad_per_nm: p.value,
            compliance_rad_per_nm_1sigma: p.sigma,
            identifiable: p.identifiable,
        })
        .collect();
    RobotParamsJson { joints, link_length_m, joint_compliance }
}

/// The `identified` JSON block.
pub fn identified_json(id: &Identification, a: &Chain, b: &Chain) -> IdentifiedJson {
    IdentifiedJson {
        parameters: id.params_asked.to_string(),
        a: robot_json(id, Side::A, a),
        b: robot_json(id, Side::B, b),
        singular_values: id.singular_values.clone(),
        unidentifiable: id
            .unidentifiable
            .iter()
            .map(|u| UnidentifiableJson {
                parameters: vec![u.parameter.clone()],
                reason: u.reason.clone(),
                structural: u.structural,
                absorbed_by_base_per_unit: u.absorbed_by_base,
            })
            .collect(),
        min_clasps: id.min_clasps,
        kinematic_prior: id.prior.map(|p| [p.zero_offset_sigma_rad, p.link_length_sigma_m]),
        residual_test: id.residual_test.map(|t| {
            serde_json::json!({
                "rss_base_only_m2": t.rss_base_only,
                "rss_identified_m2": t.rss_identified,
                "parameters_added": t.added,
                "f": t.f,
                "p_value": t.p_value,
            })
        }),
    }
}

/// The identification's text: per joint the offset in degrees (as a pendant shows it) and the
/// length correction in mm, each with its 1-sigma or `held`; then what is held and why.
pub fn identification_text(id: &Identification, a: &Chain, b: &Chain) -> String {
    let mut s = String::new();
    if id.params_asked.is_empty() {
        if let Some(p) = id.prior {
            let _ = writeln!(
                s,
                "kinematic prior in the uncertainty: zero offsets {:.4} deg, link lengths {:.3} mm (1-sigma, every joint)",
                p.zero_offset_sigma_rad.to_degrees(),
                p.link_length_sigma_m * 1e3
            );
        }
        if let Some(t) = id.residual_test {
            let _ = writeln!(
                s,
                "residual test: fitting {} joint offsets and link lengths leaves {:.0}% of the residual sum (F = {:.2}, p = {:.2e})",
                t.added,
                100.0 * t.rss_identified / t.rss_base_only.max(1e-300),
                t.f,
                t.p_value
            );
        }
        return s;
    }
    let kept = id.params.iter().filter(|p| p.identifiable).count();
    let _ = writeln!(
        s,
        "identified {} with the base transform: {kept} parameters from {} clasps (at least {} needed)",
        id.params_asked,
        id.calibration.clasp_ids.len(),
        id.min_clasps
    );
    for (side, chain, label) in [(Side::A, a, "robot A"), (Side::B, b, "robot B")] {
        let compliance_head = if id.params_asked.compliance { "compliance urad/(N m)" } else { "" };
        let head = format!("  {label:<22} {:>20} {:>22} {:>24}", "zero offset deg", "link length mm", compliance_head);
        let _ = writeln!(s, "{}", head.trim_end());
        for (j, cj) in chain.joints().iter().enumerate() {
            let cell = |kind: ParamKind| -> String {
                match id.params.iter().find(|p| p.param.side == side && p.param.kind == kind && p.param.joint == j) {
                    None => "-".into(),
                    Some(p) if !p.identifiable => "held".into(),
                    Some(p) => {
                        let scale = match (kind, cj.kind) {
                            (ParamKind::ZeroOffset, JointKind::Prismatic) => 1e3,
                            (ParamKind::ZeroOffset, _) => 1f64.to_degrees(),
                            (ParamKind::LinkLength, _) => 1e3,
                            (ParamKind::Compliance, _) => 1e6,
                        };
                        format!("{:+.4} ± {:.4}", p.value * scale, p.sigma.unwrap_or(f64::NAN) * scale)
                    }
                }
            };
            let line = format!(
                "  {:<22} {:>20} {:>22} {:>24}",
                cj.name,
                cell(ParamKind::ZeroOffset),
                cell(ParamKind::LinkLength),
                if id.params_asked.compliance { cell(ParamKind::Compliance) } else { String::new() }
            );
            let _ = writeln!(s, "{}", line.trim_end());
        }
    }
    if !id.unidentifiable.is_empty() {
        let _ = writeln!(s, "held at zero (the clasps cannot determine them):");
        for u in &id.unidentifiable {
            let _ = writeln!(s, "  {}: {}", u.parameter, u.reason);
        }
    }
    let sv: Vec<String> = id.singular_values.iter().map(|v| format!("{v:.3e}")).collect();
    let _ = writeln!(s, "identification Jacobian singular values (unit columns): {}", sv.join(" "));
    s
}
