//! What one clasp comes to: a record of its readings with the truth beside them, or a failure
//! and its kind. The phase machine (`sequence`) makes them; events carry them to observers.

use super::truth::ClaspTruth;

/// Why a clasp failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureKind {
    /// A target no arm pose reaches (IK, limits, singularity).
    Unreachable,
    /// A and B touched outside the grip during a move.
    Collision,
    /// The fingers closed on nothing.
    NoContact,
    /// The joints did not settle in time.
    NoSettling,
    /// The clasp settled with the probe off its seat: the fingers stand short of their seated
    /// stroke (the ball stopped up a groove's wall, where friction holds it against the
    /// groove's drive, or slipped under a load).
    NotSeated,
    /// NaN or runaway velocities.
    Diverged,
}

impl std::fmt::Display for FailureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FailureKind::Unreachable => "unreachable",
            FailureKind::Collision => "collision",
            FailureKind::NoContact => "no contact",
            FailureKind::NoSettling => "no settling",
            FailureKind::NotSeated => "not seated",
            FailureKind::Diverged => "diverged",
        })
    }
}

impl FailureKind {
    /// Every kind.
    pub const ALL: [FailureKind; 6] = [
        FailureKind::Unreachable,
        FailureKind::Collision,
        FailureKind::NoContact,
        FailureKind::NoSettling,
        FailureKind::NotSeated,
        FailureKind::Diverged,
    ];
}

impl std::str::FromStr for FailureKind {
    type Err = String;

    /// The kind by its name as displayed (`no contact`).
    fn from_str(s: &str) -> Result<FailureKind, String> {
        FailureKind::ALL.into_iter().find(|k| k.to_string() == s).ok_or_else(|| format!("`{s}` is no clasp failure"))
    }
}

/// A failed clasp.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ClaspFailure {
    /// Clasp id.
    pub clasp: String,
    /// Kind.
    pub kind: FailureKind,
    /// Details.
    pub message: String,
}

/// One successful clasp.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaspRecord {
    /// Clasp id.
    pub id: String,
    /// A's encoder readings (rad).
    pub q_a: Vec<f64>,
    /// B's encoder readings (rad).
    pub q_b: Vec<f64>,
    /// The truth beside them.
    pub truth: ClaspTruth,
}
