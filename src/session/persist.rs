//! When the world state is to be written: what a restart needs at once, at the end of the turn
//! that accepted it; what only moved, at most once a `state_position_period_s`.

use std::time::{Duration, Instant};

use crate::params::Params;

pub(super) struct PersistSchedule {
    /// Whether the node keeps a world state at all (`state_enabled`).
    pub enabled: bool,
    /// Something a restart needs at once was accepted since the last write (a report, a
    /// collected cluster, a lost UAV, a parameter, a clear).
    pub urgent: bool,
    /// A UAV or battery state only moved on since the last write.
    pub moved: bool,
    /// When the last write was asked for.
    last_write: Option<Instant>,
}

impl PersistSchedule {
    pub fn new(enabled: bool) -> Self {
        Self {
            enabled,
            urgent: false,
            moved: false,
            last_write: None,
        }
    }

    /// When what only moved is to be written (the loop wakes up for it); `None`: nothing only
    /// moved, or nothing is kept.
    pub(crate) fn moved_due(&self, now: Instant, params: &Params) -> Option<Instant> {
        if !self.enabled || !self.moved {
            return None;
        }
        Some(
            self.last_write
                .map_or(now, |at| at + position_period(params)),
        )
    }

    /// Whether the state is to be written at `now`.
    pub(crate) fn due(&self, now: Instant, params: &Params) -> bool {
        self.enabled && (self.urgent || self.moved_due(now, params).is_some_and(|at| at <= now))
    }

    /// A write was asked for at `now`: everything so far is in it.
    pub fn written(&mut self, now: Instant) {
        self.urgent = false;
        self.moved = false;
        self.last_write = Some(now);
    }
}

/// How often a state that only moved is written (`state_position_period_s`, validated to a
/// finite range).
fn position_period(params: &Params) -> Duration {
    Duration::try_from_secs_f64(params.node.state_position_period_s).unwrap_or(Duration::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::NodeParams;

    #[test]
    fn positions_wait_for_their_period_and_what_a_restart_needs_does_not() {
        let params = Params::default();
        let period = Duration::from_secs_f64(params.node.state_position_period_s);
        let half = period / 2;
        let mut schedule = PersistSchedule::new(true);
        let t0 = Instant::now();
        assert!(
            !schedule.due(t0, &params),
            "nothing accepted, nothing to write"
        );
        assert_eq!(schedule.moved_due(t0, &params), None);
        schedule.moved = true;
        assert!(
            schedule.due(t0, &params),
            "the first position is written at once"
        );
        schedule.written(t0);
        schedule.moved = true;
        assert!(
            !schedule.due(t0 + half, &params),
            "then at most once a period"
        );
        assert_eq!(schedule.moved_due(t0 + half, &params), Some(t0 + period));
        assert!(schedule.due(t0 + period, &params));
        let every_state = Params {
            node: NodeParams {
                state_position_period_s: 0.0,
                ..NodeParams::default()
            },
            ..Params::default()
        };
        assert!(
            schedule.due(t0, &every_state),
            "period 0: every state at once"
        );
        schedule.urgent = true;
        assert!(
            schedule.due(t0 + half, &params),
            "a report is written at once"
        );
        let off = PersistSchedule {
            moved: true,
            urgent: true,
            ..PersistSchedule::new(false)
        };
        assert!(!off.due(t0, &params), "no state kept: nothing written");
        assert_eq!(off.moved_due(t0, &params), None, "and no wake-up");
    }
}
