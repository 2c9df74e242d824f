//! Typed errors of the calibration core: every refusal names the clasp, the method or the figure behind it.

use super::Estimate;

/// Why a point set has no unique base transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Degeneracy {
    /// All clasp points coincide.
    Coincident,
    /// The clasp points lie on one line: rotation about it is unobservable.
    Collinear,
    /// The clasp points lie in one plane: eq. 13's difference matrix is singular (Gan & Dai only).
    Coplanar,
}

impl std::fmt::Display for Degeneracy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Degeneracy::Coincident => "coincident",
            Degeneracy::Collinear => "collinear",
            Degeneracy::Coplanar => "coplanar",
        })
    }
}

/// An error of the calibration core.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CalibError {
    /// The method needs more clasps than it was given.
    #[error("method `{method}` needs at least {needed} clasps, got {got}")]
    TooFewClasps {
        /// Method name.
        method: &'static str,
        /// Minimum number of clasps.
        needed: usize,
        /// Number given.
        got: usize,
    },
    /// A coordinate or weight is NaN or infinite.
    #[error("clasp `{clasp}`: {field} is not a finite number ({value})")]
    NonFinite {
        /// Clasp id.
        clasp: String,
        /// Which value (`a_x_m`, `weight`, ...).
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A per-clasp weight is negative, or all weights are zero.
    #[error("clasp `{clasp}`: weight {weight} is not usable (weights must be >= 0 and not all 0)")]
    BadWeight {
        /// Clasp id.
        clasp: String,
        /// The weight.
        weight: f64,
    },
    /// The given point noise sigma is not a positive finite number.
    #[error("point noise sigma must be a positive finite number of metres, got {0}")]
    BadSigma(f64),
    /// The clasp points do not determine the transform.
    #[error(
        "the clasp points are {kind}: method `{method}` cannot determine the transform \
         (centred spread singular values {singular_values_m:?} m, relative {relative:.3e})"
    )]
    Degenerate {
        /// Kind of degeneracy.
        kind: Degeneracy,
        /// Method name.
        method: &'static str,
        /// RMS extents of the centred point set along its principal axes (m), largest first.
        singular_values_m: [f64; 3],
        /// The relevant singular value over the largest.
        relative: f64,
    },
    /// The clasp points span a direction the method needs by less than
    /// [`SPREAD_OVER_NOISE`](super::SPREAD_OVER_NOISE) times the point noise: the rotation about
    /// the remaining axis (or out of the plane) is not determined.
    #[error(
        "the clasp points are all but {kind}: their spread across the {what} is {spread_m:.3e} m, \
         not clearly above the point noise {noise_m:.3e} m (at least {} times the noise is needed), \
         so method `{method}` cannot determine the rotation (centred spread singular values \
         {singular_values_m:?} m): spread the clasps over all three directions of the workspace",
        super::SPREAD_OVER_NOISE
    )]
    Undetermined {
        /// Kind of (near) degeneracy.
        kind: Degeneracy,
        /// "line" or "plane".
        what: &'static str,
        /// Method name.
        method: &'static str,
        /// The spread the method needs (m).
        spread_m: f64,
        /// The point noise it is compared with (m).
        noise_m: f64,
        /// RMS extents of the centred point set along its principal axes (m), largest first.
        singular_values_m: [f64; 3],
    },
    /// A coordinate is farther from its base than any robot reaches: not a clasp point in metres.
    #[error(
        "clasp `{clasp}`: {field} = {value} m is more than {bound_m} m from the base, beyond any robot's \
         reach (the points are in metres: are they in millimetres?)"
    )]
    OutOfReach {
        /// Clasp id.
        clasp: String,
        /// Which value (`a_x_m`, ...).
        field: &'static str,
        /// The value found (m).
        value: f64,
        /// The bound (m).
        bound_m: f64,
    },
    /// The fit leaves residuals no clasp can produce: the input is not what it claims to be
    /// (readings in degrees, the wrong URDF or tool, mislabelled joints, the two points of a
    /// row from different clasps).
    #[error(
        "method `{method}` leaves an rms residual of {:.3} mm over the {kept} clasps it kept (worst: clasp \
         `{worst_clasp}`, {:.3} mm), beyond the {:.1} mm that any clasp of two robots within their \
         accuracy can leave: these are not clasp points of one transform",
        rms_m * 1e3, worst_m * 1e3, bound_m * 1e3
    )]
    Implausible {
        /// Method name.
        method: &'static str,
        /// RMS residual norm over the clasps kept (m).
        rms_m: f64,
        /// Clasps kept (weight above zero, not outliers).
        kept: usize,
        /// The clasp with the largest residual.
        worst_clasp: String,
        /// Its residual norm (m).
        worst_m: f64,
        /// The plausibility bound (m).
        bound_m: f64,
    },
    /// A clasp's joint readings do not fit the robots' chains (count, NaN).
    #[error("clasp `{clasp}`: {message}")]
    BadReadings {
        /// Clasp id.
        clasp: String,
        /// What is wrong.
        message: String,
    },
    /// The kinematic prior is not a pair of finite non-negative sigmas.
    #[error("kinematic prior sigmas must be finite and >= 0, got {0}")]
    BadPrior(String),
    /// The iterative refinement did not converge; its last estimate is kept.
    #[error("refinement did not converge in {iterations} iterations (last step {last_step:.3e})")]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Norm of the last parameter step (rad and m).
        last_step: f64,
        /// The last estimate reached.
        last: Box<Estimate>,
    },
}
