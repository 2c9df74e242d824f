//! Wall time per physics step, split by whether the clasp is closed (the fingers closing,
//! squeezing, settling, disturbed or read: the two arms in contact) — for the step benchmark
//! and the side-by-side comparison with a MuJoCo cell (`benches/mujoco/compare.sh`).

use std::time::{Duration, Instant};

use super::cell::Cell;
use super::events::{Event, Observer, Phase};

/// An observer that times every step (from the end of the previous one, so it includes the
/// controllers' own work between steps).
#[derive(Debug, Default, Clone)]
pub struct StepTimer {
    last: Option<Instant>,
    clasped: bool,
    /// Steps timed, and their total wall time, while clasped.
    pub in_contact: (u64, Duration),
    /// Steps timed, and their total wall time, otherwise.
    pub free: (u64, Duration),
}

impl StepTimer {
    /// Mean wall time of a clasped step (us); NaN before one.
    pub fn in_contact_us(&self) -> f64 {
        self.in_contact.1.as_secs_f64() * 1e6 / self.in_contact.0 as f64
    }

    /// Mean wall time of any step (us).
    pub fn all_us(&self) -> f64 {
        (self.in_contact.1 + self.free.1).as_secs_f64() * 1e6 / (self.in_contact.0 + self.free.0) as f64
    }
}

impl Observer for StepTimer {
    fn step(&mut self, _cell: &Cell) {
        let now = Instant::now();
        if let Some(last) = self.last {
            let slot = if self.clasped { &mut self.in_contact } else { &mut self.free };
            slot.0 += 1;
            slot.1 += now - last;
        }
        self.last = Some(now);
    }

    fn event(&mut self, _cell: &Cell, event: &Event) {
        match event {
            Event::Phase { phase, .. } => {
                self.clasped =
                    matches!(phase, Phase::Close | Phase::Float | Phase::Disturb | Phase::Resettle | Phase::Read);
            }
            // planning and calibrating between clasps is not a step's time
            Event::Started { .. } | Event::Read(_) | Event::Failed(_) => self.last = None,
            _ => {}
        }
    }
}
