//! Every entity path, timeline-free, in one place: what a recording holds and where.

/// The planned probe centres.
pub const PLAN_TARGETS: &str = "world/plan/targets";
/// The predicted uncertainty ellipsoid of B's base origin.
pub const PLAN_ELLIPSOID: &str = "world/plan/base_b_1sigma";
/// How much the predicted ellipsoid is magnified.
pub const ELLIPSOID_SCALE: f64 = 1000.0;

/// Application id of every recording.
pub const APP_ID: &str = "handclasp";
/// Root of the 3D scene.
pub const WORLD: &str = "world";
/// Calibration error series (per solver).
pub const ERRORS: &str = "errors";
/// Finger position series.
pub const FINGERS: &str = "plots/fingers";
/// The final report document.
pub const REPORT: &str = "report";
/// Text log of warnings and failed clasps.
pub const LOG: &str = "log";
/// Misalignment arrows, one per successful clasp so far.
pub const MISALIGNMENT: &str = "world/clasps/misalignment";
/// Per-clasp series on the `clasp` timeline: misalignment, centring and slip (mm).
pub const CLASP_SERIES: &str = "clasps";
/// A frame that follows B's clasp centre (its TCP), the origin of the close-up view.
pub const CLASP_FOLLOW: &str = "world/clasp_follow";
/// Scale of the misalignment arrows (0.1 mm shows as 10 mm).
pub const MISALIGNMENT_SCALE: f32 = 100.0;
/// Decimation rate of the `sim_time` timeline (Hz).
pub const RATE_HZ: f64 = 60.0;
/// Root of a stress campaign's recording.
pub const STRESS: &str = "stress";

/// Robot A's and B's link entities.
pub const ROBOT_A: &str = "world/a";
/// Robot B's.
pub const ROBOT_B: &str = "world/b";
/// The world origin's axes.
pub const ORIGIN: &str = "world/origin";
/// The true base frames (`TRUTH/base_a`, `TRUTH/base_b`).
pub const TRUTH: &str = "world/truth";
/// The TCPs, commanded and actual (`TCP/a`, `TCP/b`).
pub const TCP: &str = "world/tcp";
/// The finger-probe contact points.
pub const CONTACTS: &str = "world/contacts";
/// Their forces.
pub const CONTACT_FORCES: &str = "world/contacts/force";
/// The true probe centres of the clasps so far.
pub const PROBES_TRUE: &str = "world/clasps/probe_true";
/// The true clasp centres of the clasps so far.
pub const CLASP_CENTRES_TRUE: &str = "world/clasps/clasp_centre_true";
/// The clasp points through A's nominal model.
pub const NOMINAL_FK_A: &str = "world/clasps/nominal_fk_a";
/// Through B's.
pub const NOMINAL_FK_B: &str = "world/clasps/nominal_fk_b";
/// Each method's running estimate of B's base (`ESTIMATE/<method>`).
pub const ESTIMATE: &str = "world/estimate";
