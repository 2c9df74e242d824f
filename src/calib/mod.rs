//! The calibration core: clasp point pairs in, `base_a_from_base_b` out, with diagnostics.
//!
//! Pure math on nalgebra `f64`: nothing here knows the simulator, the viewer, the command
//! line or the scene files. A user with real robots uses it through [`calibrate`].
//!
//! Conventions: a transform `a_from_b` maps coordinates in frame b to frame a, so
//! `p_in_a = base_a_from_base_b * p_in_b`. Metres and radians throughout; quaternions are
//! `(w, x, y, z)`; rotation errors are left increments about base A's axes.

pub mod cell;
mod error;
pub mod forms;
mod gan_dai;
mod horn;
mod identify;
mod problem;
mod refine;
mod rotation;
mod solve;
mod svd;
mod uncertainty;

pub use cell::{
    CellCalibration, CellEdge, CellError, CellIdentifyStep, CellOptions, CellPrior, CellProblem, ClaspDerivatives,
    IdentifiedEdge, calibrate_cell, identify_step,
};
pub use error::{CalibError, Degeneracy};
pub use forms::TransformError;
pub use gan_dai::{gan_dai, preliminary_rotation};
pub use horn::horn;
pub use identify::{
    INDEPENDENT_MIN, Identification, IdentifyOptions, JointClasp, KinematicPrior, Param, ParamEstimate, ParamKind,
    ParamSet, RESIDUAL_TEST_P, ResidualTest, Side, Unidentifiable, UnknownParamSet, chi_square_tail, clasp_jacobian,
    determinable, determinable_at, f_distribution_tail, identify, param_name, parameters,
};
pub use problem::{
    COINCIDENT_M, ClaspPair, Conditioning, DEGENERATE_RELATIVE, MAX_REACH_M, MAX_RMS_RESIDUAL_M,
    NEAR_DEGENERATE_CONDITION, SPREAD_OVER_NOISE,
};
pub(crate) use problem::{check_spread, validate};
pub use refine::{
    CAUCHY_DEFAULT, HUBER_DEFAULT, Loss, OUTLIER_THRESHOLD, RefineOptions, Refined, refine, robust_scale,
    scale_and_outliers,
};
pub use rotation::{OrthonormalizeRoute, nearest_rotation, quaternion_gain_matrix};
pub use solve::{CalibOptions, Calibration, Method, Warning, calibrate, estimate};
pub use svd::svd;
pub use uncertainty::{Uncertainty, cramer_rao, gan_dai_covariance, m_estimator_covariance};

/// An estimate of `base_a_from_base_b`.
pub type Estimate = nalgebra::Isometry3<f64>;
