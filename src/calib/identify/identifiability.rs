//! Which parameters the clasps determine: pivoted QR after the base columns, the generic
//! clasps that tell structural from these clasps', and the reasons in words.

use nalgebra::{DMatrix, DVector, Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::params::{JointClasp, Param, ParamKind, Side, param_name};
use crate::kinematics::{Chain, JointKind};

/// A parameter is kept while its part independent of the kept columns exceeds this share of
/// its whole effect (unit-norm columns): below it, the clasps determine it to no better than
/// a thousand times the noise of a well-determined one.
pub const INDEPENDENT_MIN: f64 = 1e-3;
/// A column whose RMS effect per clasp is below this (m per rad or per m) moves no clasp point.
pub(super) const NO_EFFECT_M: f64 = 1e-9;

/// Unit-norm columns (a zero column stays zero) and the norms.
pub(super) fn normalised(jac: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let mut out = jac.clone();
    let norms: Vec<f64> = (0..jac.ncols()).map(|k| jac.column(k).norm()).collect();
    for (k, n) in norms.iter().enumerate() {
        if *n > 0.0 {
            out.column_mut(k).scale_mut(1.0 / n);
        }
    }
    (out, norms)
}

/// Pivoted Gram–Schmidt after the six base columns: the candidate columns (indices into
/// `jac`'s columns past 6) kept, in pivot order, and the rest.
pub(super) fn select(jac: &DMatrix<f64>, candidates: &[usize]) -> (Vec<usize>, Vec<usize>) {
    select_after(jac, 6, candidates)
}

/// [`select`] after the first `bases` columns (a cell's: six per robot but the reference).
pub(crate) fn select_after(jac: &DMatrix<f64>, bases: usize, candidates: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let rows = jac.nrows();
    let per_clasp = (rows as f64 / 3.0).sqrt().max(1.0);
    let (unit, norms) = normalised(jac);
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let orth = |v: &DVector<f64>, basis: &[DVector<f64>]| {
        let mut w = v.clone();
        for _ in 0..2 {
            for q in basis {
                let d = q.dot(&w);
                w.axpy(-d, q, 1.0);
            }
        }
        w
    };
    for k in 0..bases {
        let w = orth(&unit.column(k).into_owned(), &basis);
        let n = w.norm();
        if n > 1e-12 {
            basis.push(w / n);
        }
    }
    let mut left: Vec<usize> = candidates.iter().copied().filter(|&k| norms[k] / per_clasp > NO_EFFECT_M).collect();
    let mut held: Vec<usize> = candidates.iter().copied().filter(|k| !left.contains(k)).collect();
    let mut kept = Vec::new();
    while !left.is_empty() {
        let (pos, w, n) = left
            .iter()
            .enumerate()
            .map(|(pos, &k)| {
                let w = orth(&unit.column(k).into_owned(), &basis);
                let n = w.norm();
                (pos, w, n)
            })
            .fold((0, DVector::zeros(rows), -1.0), |best, c| if c.2 > best.2 { c } else { best });
        if n <= INDEPENDENT_MIN {
            break;
        }
        kept.push(left.remove(pos));
        basis.push(w / n);
    }
    held.extend(left);
    held.sort_unstable();
    (kept, held)
}

/// Least-squares coefficients of column `k` over columns `over` (physical units).
pub(super) fn combination(jac: &DMatrix<f64>, k: usize, over: &[usize]) -> DVector<f64> {
    let m = DMatrix::from_fn(jac.nrows(), over.len(), |i, j| jac[(i, over[j])]);
    let y = jac.column(k).into_owned();
    m.svd(true, true).solve(&y, 1e-12).unwrap_or_else(|_| DVector::zeros(over.len()))
}

/// Generic clasps near the user's: each clasp's B joints turned at random (up to 0.3 rad),
/// and A's joints found by position-only IK (from a wrist turned at random) to meet B's TCP
/// through the current base estimate, so the pairs are consistent as real clasps are. The
/// structural identifiability is judged on these; the user's clasps are used where IK fails.
pub(super) fn generic_clasps(
    clasps: &[JointClasp],
    a: &Chain,
    b: &Chain,
    x: &Isometry3<f64>,
    n: usize,
) -> Vec<JointClasp> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x1d3_7f1f);
    let mut out = Vec::with_capacity(n);
    for k in 0..4 * n {
        if out.len() == n {
            break;
        }
        let c = &clasps[k % clasps.len()];
        let q_b: Vec<f64> = c
            .q_b
            .iter()
            .zip(b.joints())
            .map(|(q, j)| (q + rng.random_range(-0.3..0.3)).clamp(j.lower, j.upper))
            .collect();
        let p = x.transform_point(&Point3::from(b.base_from_tip(&q_b).translation.vector));
        let start: Vec<f64> = c
            .q_a
            .iter()
            .zip(a.joints())
            .enumerate()
            .map(
                |(i, (q, j))| {
                    if i + 3 >= a.dof() { (q + rng.random_range(-0.5..0.5)).clamp(j.lower, j.upper) } else { *q }
                },
            )
            .collect();
        if let Some(q_a) = crate::kinematics::reach(a, &p, &start) {
            // the load of the clasp it was drawn near: close enough to judge what is determinable
            out.push(JointClasp { id: format!("generic{k}"), q_a, q_b, torques: c.torques.clone() });
        }
    }
    if out.len() < n {
        out.extend(clasps.iter().cloned());
    }
    out
}

/// Why a parameter is held.
pub(super) enum Held {
    /// Its column is (all but) a combination of the base and kept columns.
    Dependent {
        /// At generic clasps too.
        structural: bool,
    },
    /// Determined by these clasps, but to no better than the prior: `(sigma, prior sigma)`.
    PriorBetter(f64, f64),
}

/// The words for why parameter `p` (column `k` of `jac`: base 6, then `cands`) is held, with
/// what the estimate absorbs of it (`coef`: its combination of the base and kept columns).
#[allow(clippy::too_many_arguments)]
pub(super) fn reason(
    p: &Param,
    a: &Chain,
    b: &Chain,
    x: &Isometry3<f64>,
    why: &Held,
    jac: &DMatrix<f64>,
    k: usize,
    kept: &[(usize, Param)],
    coef: &DVector<f64>,
) -> String {
    let chain = if p.side == Side::A { a } else { b };
    let robot = if p.side == Side::A { "A" } else { "B" };
    let joint = &chain.joints()[p.joint];
    let (what, unit, per_unit) = match (p.kind, joint.kind) {
        (ParamKind::ZeroOffset, JointKind::Prismatic) => ("offset", "mm", 1e-3),
        (ParamKind::ZeroOffset, _) => ("offset", "deg", 1f64.to_radians()),
        (ParamKind::LinkLength, _) => ("length", "mm", 1e-3),
        (ParamKind::Compliance, _) => ("compliance", "urad/(N m)", 1e-6),
    };
    let col = jac.column(k);
    let per_clasp = (jac.nrows() as f64 / 3.0).sqrt();
    if let Held::PriorBetter(sigma, prior) = why {
        return format!(
            "these clasps determine it to ±{:.4} {unit}, no better than the prior's ±{:.4} {unit}: it stays at \
             zero and the prior's spread is in the uncertainty",
            sigma / per_unit,
            prior / per_unit
        );
    }
    let structural = matches!(why, Held::Dependent { structural: true });
    if col.norm() / per_clasp <= NO_EFFECT_M {
        return match p.kind {
            ParamKind::ZeroOffset => format!(
                "robot {robot}'s joint `{}` turns about an axis through the TCP at every clasp: its {what} moves no clasp point",
                joint.name
            ),
            ParamKind::LinkLength => format!("lengthening joint `{}`'s origin moves no clasp point", joint.name),
            ParamKind::Compliance => format!(
                "robot {robot}'s joint `{}` carries no holding torque at these clasps (or turns about an axis \
                 through the TCP): its compliance moves no clasp point",
                joint.name
            ),
        };
    }
    let head = if structural { "no clasp set can determine it" } else { "these clasps do not determine it" };
    let base_cols: Vec<usize> = (0..6).collect();
    let on_base = combination(jac, k, &base_cols);
    let base_fit = (DMatrix::from_fn(jac.nrows(), 6, |i, j| jac[(i, j)]) * &on_base - col).norm() / col.norm();
    if base_fit <= INDEPENDENT_MIN {
        let first = if p.joint == 0 {
            format!(": robot {robot}'s first joint carries all its points rigidly")
        } else {
            String::new()
        };
        let omega = Vector3::new(on_base[0], on_base[1], on_base[2]) * per_unit;
        let shift = Vector3::new(on_base[3], on_base[4], on_base[5]) * per_unit;
        return if omega.norm() > 1e-12 {
            // Turning every point of base A about the line through c is X' = M X with
            // dt = omega x (t - c), so c (across the line) = t + omega x dt / |omega|^2.
            let axis = omega.normalize();
            let t = x.translation.vector;
            let c = (t - axis * axis.dot(&t) + omega.cross(&shift) / omega.norm_squared()) * 1e3;
            let pitch = shift.dot(&axis) * 1e3;
            format!(
                "{head}{first}; it is the same as turning the base transform about the line through \
                 ({:.1}, {:.1}, {:.1}) mm along ({:.3}, {:.3}, {:.3}) of base A, {:.4} deg per {unit}{}, which the \
                 estimate absorbs",
                c.x,
                c.y,
                c.z,
                axis.x,
                axis.y,
                axis.z,
                omega.norm().to_degrees(),
                if pitch.abs() > 1e-6 { format!(" with {pitch:.4} mm along it") } else { String::new() }
            )
        } else {
            let dir = shift.normalize();
            format!(
                "{head}{first}; 1 {unit} of it is the same as shifting the base transform by {:.4} mm along \
                 ({:.3}, {:.3}, {:.3}) of base A, which the estimate absorbs",
                shift.norm() * 1e3,
                dir.x,
                dir.y,
                dir.z
            )
        };
    }
    let mut parts: Vec<(f64, String)> = kept
        .iter()
        .enumerate()
        .map(|(m, (col_k, q))| ((jac.column(*col_k) * coef[6 + m]).norm() / col.norm(), param_name(q, a, b)))
        .collect();
    parts.sort_by(|x, y| y.0.total_cmp(&x.0));
    let names: Vec<String> = parts.iter().take(4).map(|(w, n)| format!("{n} ({:.0}%)", w * 100.0)).collect();
    format!(
        "{head}: its effect on the clasp points is a combination of the base transform and {} (each term's size \
         relative to its own)",
        names.join(", ")
    )
}
