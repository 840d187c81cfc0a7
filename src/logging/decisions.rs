//! Replaying the session's decisions: the recorded turns (`SessionTurn`), with the recorded
//! reports, UAV states and battery states as their inputs and the recorded times as their
//! clock, go through a new `Session`; every turn must have the effects the node's had (jobs
//! posted, plans published and numbered, world state writes, services answered), and every
//! published plan must have been planned from a job the replayed session posted.

use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::interfaces::messages::{BatteryState, ClusterReport, SessionTurn, UavState};
use crate::interfaces::plan_input::PlanInput;
use crate::params::Params;
use crate::plan::FleetPlan;
use crate::session::lifecycle::Transition;
use crate::session::world_state::WorldState;
use crate::session::{Effect, Input, Planned, Session};

/// Each recorded plan's inputs by `plan_seq` (or why they are unusable), and which improving
/// plan of its job it is (`None`: the final one).
pub(super) type LoggedInputs = BTreeMap<u32, Result<(PlanInput, Option<u32>), String>>;

/// A recorded input message, and the topic it came on (which names its UAV).
pub(super) enum Heard {
    Report(ClusterReport),
    State {
        topic: String,
        state: UavState,
    },
    Battery {
        topic: String,
        battery: BatteryState,
    },
}

/// What the recording holds for this check, in recording order.
pub(super) enum Recorded {
    Heard(Heard),
    Turn(SessionTurn),
}

/// How many turns were made again, and every way they differ from the node's.
#[derive(Debug, Default)]
pub struct Decisions {
    pub turns_checked: usize,
    pub differences: Vec<String>,
}

/// Replays `events`; `inputs` are the recorded plans' inputs by `plan_seq`. A file without
/// the session's first turn (a recording of an older node, or a file after rotation) has no
/// decisions to check.
pub(super) fn check(events: Vec<Recorded>, inputs: &LoggedInputs) -> Decisions {
    let mut decisions = Decisions::default();
    let mut events = events.into_iter();
    // A turn records its input messages as it reads them, before the turn itself: what the
    // first turn heard comes before it (a message already waiting when the node started).
    let mut heard_first = VecDeque::new();
    let first = loop {
        match events.next() {
            None => return decisions,
            Some(Recorded::Heard(heard)) => heard_first.push_back(heard),
            Some(Recorded::Turn(turn)) if !turn.session_params.is_empty() => break turn,
            Some(Recorded::Turn(_)) => heard_first.clear(),
        }
    };
    let mut replay = match Replay::start(&first) {
        Ok(replay) => replay,
        Err(e) => {
            decisions
                .differences
                .push(format!("the first session turn: {e}"));
            return decisions;
        }
    };
    replay.heard = heard_first;
    for event in std::iter::once(Recorded::Turn(first)).chain(events) {
        match event {
            Recorded::Heard(heard) => replay.heard.push_back(heard),
            Recorded::Turn(turn) => {
                decisions.turns_checked += 1;
                if let Err(difference) = replay.turn(&turn, inputs) {
                    decisions.differences.push(format!(
                        "session turn {} at {:.6} s: {difference}",
                        decisions.turns_checked,
                        turn.time_ns as f64 * 1e-9
                    ));
                    // What follows depends on this turn: one difference says it.
                    break;
                }
            }
        }
    }
    decisions
}

/// A session made again, turn by turn.
struct Replay {
    session: Session,
    /// When the replayed session started: turn times count from here.
    started: Instant,
    params: Params,
    /// The UAVs' names, in the session's order (empty: the node's own).
    uav_names: Vec<String>,
    /// Recorded input messages not yet taken by a turn.
    heard: VecDeque<Heard>,
    /// The jobs the replayed session posted; a published plan was planned from one of them,
    /// from `first_unplanned_job` on.
    jobs: Vec<PlanInput>,
    first_unplanned_job: usize,
}

impl Replay {
    fn start(first: &SessionTurn) -> Result<Self, String> {
        let session_params: Params = serde_json::from_str(&first.session_params)
            .map_err(|e| format!("session_params: {e}"))?;
        let started = Instant::now();
        let mut session = Session::new(&session_params, started);
        if !first.restored.is_empty() {
            let restored: WorldState =
                serde_json::from_str(&first.restored).map_err(|e| format!("restored: {e}"))?;
            session.restore(restored, started);
        }
        Ok(Self {
            session,
            started,
            uav_names: session_params.node.fleet.clone(),
            params: session_params,
            heard: VecDeque::new(),
            jobs: Vec::new(),
            first_unplanned_job: 0,
        })
    }

    /// Makes `turn` again; `Err` says how it differs.
    fn turn(&mut self, turn: &SessionTurn, inputs: &LoggedInputs) -> Result<(), String> {
        if !turn.params.is_empty() {
            self.params = serde_json::from_str(&turn.params).map_err(|e| format!("params: {e}"))?;
        }
        let mut finished = 0;
        let mut taken = Vec::new();
        for letter in turn.inputs.chars() {
            taken.push(match letter {
                'm' => self.next_heard()?,
                's' => Input::ParamsSet,
                'r' => Input::Replan(()),
                'c' => Input::Clear(()),
                'C' | 'U' | 'A' | 'D' | 'S' | 'X' => {
                    Input::ChangeState((), Transition::of_letter(letter).flatten())
                }
                'p' => {
                    finished += 1;
                    self.finished(self.session.plan_seq() + finished, inputs)?
                }
                other => return Err(format!("unknown input letter {other:?}")),
            });
        }
        let now = self.started + Duration::from_nanos(turn.time_ns);
        let effects = self.session.turn(taken, &self.params, now);
        let letters: String = effects.iter().filter_map(Effect::letter).collect();
        if letters != turn.effects {
            return Err(format!(
                "effects {letters:?} where the node's were {:?} (a = answer, j = job, w = write \
                 the world state, p = publish, l = a lifecycle transition event)",
                turn.effects
            ));
        }
        for effect in effects {
            match effect {
                Effect::Plan(job) => self.jobs.push(*job),
                Effect::Publish { plan_seq, .. } => self.published(plan_seq, inputs)?,
                _ => {}
            }
        }
        Ok(())
    }

    /// The next recorded input message, as the session's input.
    fn next_heard(&mut self) -> Result<Input<()>, String> {
        let heard = (self.heard.pop_front())
            .ok_or("an input message the recording does not hold before the turn")?;
        let uav_of = |topic: &str| -> Result<usize, String> {
            match self.uav_names.is_empty() {
                true => Ok(0),
                false => (self.uav_names.iter())
                    .position(|name| topic.starts_with(&format!("/{name}/")))
                    .ok_or_else(|| format!("{topic}: no UAV of the fleet {:?}", self.uav_names)),
            }
        };
        Ok(match heard {
            Heard::Report(report) => Input::Report(report),
            Heard::State { topic, state } => Input::State {
                uav: uav_of(&topic)?,
                state,
            },
            Heard::Battery { topic, battery } => Input::Battery {
                uav: uav_of(&topic)?,
                battery,
            },
        })
    }

    /// The plan the planner finished, to be published as `plan_seq`: its recorded job (the
    /// session only passes it on: with its inputs unusable, which the plans' replay reports,
    /// the last job posted stands in), and a stand-in outcome.
    fn finished(&self, plan_seq: u32, inputs: &LoggedInputs) -> Result<Input<()>, String> {
        let (job, improving) = match (inputs.get(&plan_seq), self.jobs.last()) {
            (Some(Ok((job, improving))), _) => (job.clone(), *improving),
            (_, Some(last)) => (last.clone(), None),
            (_, None) => {
                return Err(format!(
                    "plan {plan_seq} finished before any job was posted"
                ))
            }
        };
        let stand_in = FleetPlan::failed(&job.params, &job.instance, "replayed");
        Ok(Input::Planned(Planned {
            job: Arc::new(job),
            outcome: stand_in,
            improving,
        }))
    }

    /// Checks that plan `plan_seq` was planned from a job the replayed session posted (when
    /// its inputs are usable; the plans' replay reports those that are not).
    fn published(&mut self, plan_seq: u32, inputs: &LoggedInputs) -> Result<(), String> {
        let Some(Ok((input, _))) = inputs.get(&plan_seq) else {
            return Ok(());
        };
        // A job posted while another was planned replaces it; improving plans share one.
        let found = (self.jobs.iter().enumerate().skip(self.first_unplanned_job))
            .find(|(_, job)| *job == input)
            .map(|(i, _)| i);
        match found {
            Some(i) => {
                self.first_unplanned_job = i;
                Ok(())
            }
            None => Err(format!(
                "plan {plan_seq} was planned from inputs the replayed session never posted"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::Cluster;

    fn report(id: u32, x: f64) -> ClusterReport {
        let cluster = Cluster {
            id,
            x,
            y: 0.0,
            node_count: 10,
        };
        ClusterReport::upsert(&cluster, "map")
    }

    /// A session driven as the node drives it, recorded as the node records it: reports in
    /// some turns, timer turns between, each job's plan finished in the next turn, and a
    /// stretch with the node deactivated (a request naming no transition in it). With
    /// `first_turn_hears`, the first turn takes a report too (one waiting at start-up).
    fn recorded_session_hearing(first_turn_hears: bool) -> (Vec<Recorded>, LoggedInputs) {
        let params = Params::default();
        let started = Instant::now();
        let mut session = Session::new(&params, started);
        let (mut events, mut inputs) = (Vec::new(), BTreeMap::new());
        let mut posted: Option<PlanInput> = None;
        for step in 0u64..40 {
            let mut turn_inputs: Vec<Input<()>> = Vec::new();
            if step % 7 == 3 || (first_turn_hears && step == 0) {
                let heard = report(step as u32 % 5, 100.0 * step as f64);
                events.push(Recorded::Heard(Heard::Report(heard.clone())));
                turn_inputs.push(Input::Report(heard));
            }
            let change_state = match step {
                20 => Some(Some(Transition::Deactivate)),
                22 => Some(None),
                27 => Some(Some(Transition::Activate)),
                _ => None,
            };
            turn_inputs.extend(change_state.map(|requested| Input::ChangeState((), requested)));
            if let Some(job) = posted.take() {
                let outcome = FleetPlan::failed(&job.params, &job.instance, "-");
                inputs.insert(session.plan_seq() + 1, Ok((job.clone(), None)));
                turn_inputs.push(Input::Planned(Planned {
                    job: Arc::new(job),
                    outcome,
                    improving: None,
                }));
            }
            let letters: String = turn_inputs.iter().map(Input::letter).collect();
            let time_ns = step * 60_000_000;
            let now = started + Duration::from_nanos(time_ns);
            let effects = session.turn(turn_inputs, &params, now);
            let first = step == 0;
            events.push(Recorded::Turn(SessionTurn {
                time_ns,
                inputs: letters,
                effects: effects.iter().filter_map(Effect::letter).collect(),
                params: match first {
                    true => serde_json::to_string(&params).unwrap(),
                    false => String::new(),
                },
                session_params: match first {
                    true => serde_json::to_string(&params).unwrap(),
                    false => String::new(),
                },
                restored: String::new(),
            }));
            for effect in effects {
                if let Effect::Plan(job) = effect {
                    posted = Some(*job);
                }
            }
        }
        (events, inputs)
    }

    fn recorded_session() -> (Vec<Recorded>, LoggedInputs) {
        recorded_session_hearing(false)
    }

    #[test]
    fn a_message_the_first_turn_heard_is_replayed_with_it() {
        let (events, inputs) = recorded_session_hearing(true);
        assert!(
            matches!(events[0], Recorded::Heard(_)),
            "recorded before its turn"
        );
        let decisions = check(events, &inputs);
        assert!(decisions.turns_checked > 0);
        assert!(
            decisions.differences.is_empty(),
            "{:?}",
            decisions.differences
        );
    }

    #[test]
    fn a_recorded_session_makes_the_same_decisions_again() {
        let (events, inputs) = recorded_session();
        let turns = events
            .iter()
            .filter(|e| matches!(e, Recorded::Turn(_)))
            .count();
        assert!(inputs.len() >= 4, "the session planned and published");
        let transitions = |turn: &SessionTurn| turn.effects.contains('l');
        assert!(events
            .iter()
            .any(|e| matches!(e, Recorded::Turn(turn) if transitions(turn))));
        let decisions = check(events, &inputs);
        assert_eq!(decisions.turns_checked, turns);
        assert!(
            decisions.differences.is_empty(),
            "{:?}",
            decisions.differences
        );

        // The deactivation replayed as a request naming no transition: the node went on.
        let (mut events, inputs) = recorded_session();
        for event in &mut events {
            if let Recorded::Turn(turn) = event {
                turn.inputs = turn.inputs.replace('D', "X");
            }
        }
        assert!(!check(events, &inputs).differences.is_empty());
    }

    #[test]
    fn a_turn_at_another_time_or_without_its_input_is_a_difference() {
        // The turn after the first report moved 140 ms later: past the debounce, it posts
        // the job the node's posted one turn later.
        let (mut events, inputs) = recorded_session();
        let report_turn = (events.iter())
            .position(|e| matches!(e, Recorded::Heard(_)))
            .unwrap()
            + 2;
        let Recorded::Turn(turn) = &mut events[report_turn] else {
            panic!("a turn follows the report's turn");
        };
        turn.time_ns += 140_000_000;
        let decisions = check(events, &inputs);
        assert_eq!(
            decisions.differences.len(),
            1,
            "{:?}",
            decisions.differences
        );
        assert!(
            decisions.differences[0].contains("where the node's were"),
            "{:?}",
            decisions.differences
        );

        let (mut events, inputs) = recorded_session();
        let first_report = (events.iter())
            .position(|e| matches!(e, Recorded::Heard(_)))
            .unwrap();
        events.remove(first_report);
        let decisions = check(events, &inputs);
        assert!(
            decisions.differences[0].contains("does not hold"),
            "{:?}",
            decisions.differences
        );
    }

    #[test]
    fn a_recording_without_the_first_turn_has_no_decisions_to_check() {
        let (events, inputs) = recorded_session();
        let after_rotation: Vec<Recorded> = events.into_iter().skip(1).collect();
        let decisions = check(after_rotation, &inputs);
        assert_eq!(decisions.turns_checked, 0);
        assert!(decisions.differences.is_empty());
    }
}
