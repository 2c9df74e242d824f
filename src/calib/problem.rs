//! The input of a calibration: clasp point pairs, their validation and their conditioning.

use nalgebra::{DMatrix, Point3, Vector3};

use super::{CalibError, Degeneracy};

pub use crate::data::ClaspPair;

/// Relative singular value below which a point set is taken as exactly degenerate.
/// Noise-free coplanar sets built in f64 sit near 1e-16; any real, noisy set sits far above.
pub const DEGENERATE_RELATIVE: f64 = 1e-9;
/// Spread (m) below which all clasp points count as one point (a nanometre).
pub const COINCIDENT_M: f64 = 1e-9;
/// Condition number above which a set is reported as near-degenerate.
pub const NEAR_DEGENERATE_CONDITION: f64 = 100.0;
/// How many times the point noise a set must spread across every direction the method needs.
/// A set of points on a line measured with noise `sigma` spreads about `sigma` across it from
/// the noise alone (up to 4 `sigma` over the estimate from few clasps): ten times leaves the
/// rotation about that direction at most `sqrt 2 / (10 sqrt N)` rad 1-sigma.
pub const SPREAD_OVER_NOISE: f64 = 10.0;
/// How far (m) from its base a clasp point may lie: beyond any robot's reach, gantries too.
pub const MAX_REACH_M: f64 = 100.0;
/// The default plausibility bound on the rms residual (m) of the clasps a fit keeps. Two
/// industrial robots' absolute errors (a few mm each, uncalibrated) leave residuals of a few
/// mm at worst; readings in degrees, a wrong URDF or mislabelled joints leave tens to
/// hundreds.
pub const MAX_RMS_RESIDUAL_M: f64 = 10e-3;

/// How well the clasp points span space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// RMS extent (m) of the centred clasp points in base A along their principal axes,
    /// largest first: the singular values of the centred N x 3 matrix over sqrt(N).
    pub singular_values_m: [f64; 3],
    /// Largest over smallest singular value (infinite when the set is flat).
    pub condition_number: f64,
}

impl Conditioning {
    /// The principal spread of a set of points: an SVD of the centred N x 3 matrix itself,
    /// not an eigen-decomposition of its scatter matrix, whose rounding (about 1e-8 of the
    /// largest spread after the square root) would hide an exactly collinear set.
    pub fn of_points<'a>(points: impl Iterator<Item = &'a Point3<f64>> + Clone) -> Conditioning {
        let points: Vec<&Point3<f64>> = points.collect();
        let n = points.len();
        if n == 0 {
            return Conditioning { singular_values_m: [0.0; 3], condition_number: f64::INFINITY };
        }
        let centroid = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n as f64;
        // at least 3 rows, so the SVD has 3 singular values (missing rows are zero)
        let centred = DMatrix::from_fn(n.max(3), 3, |i, j| points.get(i).map_or(0.0, |p| p.coords[j] - centroid[j]));
        let mut sv: Vec<f64> =
            centred.svd(false, false).singular_values.iter().map(|s| s / (n as f64).sqrt()).collect();
        sv.sort_by(|a, b| b.total_cmp(a));
        let sv = [sv[0], sv[1], sv[2]];
        Conditioning { singular_values_m: sv, condition_number: sv[0] / sv[2] }
    }

    /// Second over first singular value (collinearity) and third over first (flatness).
    pub fn relative(&self) -> (f64, f64) {
        let s = self.singular_values_m;
        if s[0] == 0.0 { (0.0, 0.0) } else { (s[1] / s[0], s[2] / s[0]) }
    }
}

/// Checks that every value is finite and every weight usable.
pub(crate) fn validate(pairs: &[ClaspPair]) -> Result<(), CalibError> {
    const FIELDS: [[&str; 3]; 2] = [["a_x_m", "a_y_m", "a_z_m"], ["b_x_m", "b_y_m", "b_z_m"]];
    for p in pairs {
        for (side, point) in [&p.p_in_a, &p.p_in_b].into_iter().enumerate() {
            for (axis, value) in point.iter().enumerate() {
                if !value.is_finite() {
                    return Err(CalibError::NonFinite {
                        clasp: p.id.clone(),
                        field: FIELDS[side][axis],
                        value: *value,
                    });
                }
                if value.abs() > MAX_REACH_M {
                    return Err(CalibError::OutOfReach {
                        clasp: p.id.clone(),
                        field: FIELDS[side][axis],
                        value: *value,
                        bound_m: MAX_REACH_M,
                    });
                }
            }
        }
        if !p.weight.is_finite() {
            return Err(CalibError::NonFinite { clasp: p.id.clone(), field: "weight", value: p.weight });
        }
        if p.weight < 0.0 {
            return Err(CalibError::BadWeight { clasp: p.id.clone(), weight: p.weight });
        }
    }
    if !pairs.is_empty() && pairs.iter().all(|p| p.weight == 0.0) {
        return Err(CalibError::BadWeight { clasp: pairs[0].id.clone(), weight: 0.0 });
    }
    Ok(())
}

/// Refuses a set whose spread (in either base) leaves the transform undetermined for `method`;
/// returns the conditioning in base A and in base B.
///
/// `need_volume` is true for methods that need non-coplanar points (Gan & Dai's eq. 13).
pub(crate) fn check_spread(
    pairs: &[ClaspPair],
    method: &'static str,
    need_volume: bool,
) -> Result<(Conditioning, Conditioning), CalibError> {
    let in_a = Conditioning::of_points(pairs.iter().filter(|p| p.weight > 0.0).map(|p| &p.p_in_a));
    let in_b = Conditioning::of_points(pairs.iter().filter(|p| p.weight > 0.0).map(|p| &p.p_in_b));
    for c in [in_a, in_b] {
        let (r2, r3) = c.relative();
        let found = if c.singular_values_m[0] < COINCIDENT_M {
            Some((Degeneracy::Coincident, 0.0))
        } else if r2 < DEGENERATE_RELATIVE {
            Some((Degeneracy::Collinear, r2))
        } else if need_volume && r3 < DEGENERATE_RELATIVE {
            Some((Degeneracy::Coplanar, r3))
        } else {
            None
        };
        if let Some((kind, relative)) = found {
            return Err(CalibError::Degenerate { kind, method, singular_values_m: c.singular_values_m, relative });
        }
    }
    Ok((in_a, in_b))
}
