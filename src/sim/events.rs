//! What a run tells its observers: every physics step, and typed events (the plan, each
//! clasp's start and phases, its readings, a retry, a failure). Recordings, progress bars and
//! diagnostics are observers; the simulation knows nothing of them.

use nalgebra::{Isometry3, Point3};

use super::cell::Cell;
use super::outcome::{ClaspFailure, ClaspRecord, FailureKind};
use crate::calib::{Method, TransformError};
use crate::plan::{ClaspPlan, Prediction};

/// The phases of one clasp, in order (see [`super::sequence`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// A moves to its clasp pose (with B's move between far stand-offs, when concurrent).
    MoveA,
    /// B moves to its far stand-off (after A, when not concurrent).
    BFar,
    /// B moves to its stand-off, the fingers opening.
    StandOff,
    /// B approaches along the probe's axis.
    Approach,
    /// The fingers close on the probe and squeeze.
    Close,
    /// B floats, and the clasp settles (under a steady load, if any).
    Float,
    /// A knock, a growing load or A's shift, once settled.
    Disturb,
    /// The clasp settles again after a disturbance.
    Resettle,
    /// The encoders are read and the truth measured.
    Read,
    /// B stiffens where it is, opens and backs off to its far stand-off.
    Release,
    /// After a failed try: B stiff where it is, open, back to the stand-off, far and home.
    Recover,
}

impl Phase {
    /// Every phase: [`Phase::SEQUENCE`], then `Recover`.
    pub const ALL: [Phase; 11] = {
        let mut all = [Phase::Recover; 11];
        let mut i = 0;
        while i < Self::SEQUENCE.len() {
            all[i] = Self::SEQUENCE[i];
            i += 1;
        }
        all
    };

    /// Its name in reports and JSON (kebab-case; also what it serialises as).
    pub fn name(self) -> &'static str {
        match self {
            Phase::MoveA => "move-a",
            Phase::BFar => "b-far",
            Phase::StandOff => "stand-off",
            Phase::Approach => "approach",
            Phase::Close => "close",
            Phase::Float => "float",
            Phase::Disturb => "disturb",
            Phase::Resettle => "resettle",
            Phase::Read => "read",
            Phase::Release => "release",
            Phase::Recover => "recover",
        }
    }

    /// The phases of a clasp, in order (`Recover` only after a failure).
    pub const SEQUENCE: [Phase; 10] = [
        Phase::MoveA,
        Phase::BFar,
        Phase::StandOff,
        Phase::Approach,
        Phase::Close,
        Phase::Float,
        Phase::Disturb,
        Phase::Resettle,
        Phase::Read,
        Phase::Release,
    ];
}

impl serde::Serialize for Phase {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Something that happened in a run.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// The clasps are planned, with the design model's prediction for them.
    Planned {
        /// The plans, in order.
        plans: &'a [ClaspPlan],
        /// The nominal guess of `base_a_from_base_b` the plans were made through.
        nominal: &'a Isometry3<f64>,
        /// The design model's prediction.
        prediction: Option<&'a Prediction>,
    },
    /// Clasp `k` of `n` begins.
    Started {
        /// Index.
        k: usize,
        /// Of.
        n: usize,
        /// Clasp id.
        clasp: &'a str,
    },
    /// A clasp enters a phase.
    Phase {
        /// Clasp id.
        clasp: &'a str,
        /// The phase.
        phase: Phase,
    },
    /// A clasp's readings are taken.
    Read(&'a ClaspRecord),
    /// A clasp failed and is tried again from its stand-off.
    Retry {
        /// Clasp id.
        clasp: &'a str,
        /// Why it failed.
        kind: FailureKind,
        /// Details.
        message: &'a str,
    },
    /// A clasp failed for good.
    Failed(&'a ClaspFailure),
    /// After a clasp's readings, the calibration from the clasps so far, judged against the
    /// truth (sent by `run`, which alone compares the two).
    Judged(&'a Judgement),
}

/// The running calibration after a clasp, as `run` judges it.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    /// Clasps so far.
    pub clasps: usize,
    /// Each clasp's point through the nominal models, in the world: (A's, B's).
    pub nominal_points_world: Vec<(Point3<f64>, Point3<f64>)>,
    /// Each method's estimate (B's base in the world through it) and its error; none before
    /// four clasps.
    pub estimates: Vec<(Method, Isometry3<f64>, TransformError)>,
}

/// Observes a run; both methods have no-op defaults.
pub trait Observer {
    /// After each physics step.
    fn step(&mut self, _cell: &Cell) {}
    /// When something happens.
    fn event(&mut self, _cell: &Cell, _event: &Event) {}
    /// Whether it wants [`Event::Judged`]: the running calibration after every clasp costs
    /// four calibrations a clasp, made only for an observer that asks.
    fn wants_judgement(&self) -> bool {
        false
    }
}

/// An observer that observes nothing.
pub struct NoObserver;
impl Observer for NoObserver {}
