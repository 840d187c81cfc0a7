//! What a lifecycle transition does to the session: its events, its effect on the mission,
//! and the answer to `~/change_state`.

use std::time::Instant;

use super::lifecycle::{LifecycleEvent, Transition};
use super::{respond_with, Effect, Level, Session, UavMission};
use crate::params::Params;

impl Session {
    /// Carries out the `~/change_state` request `request` (which asked for `requested`) at
    /// `now`: the transition's two events (into its transition state, and out of it), what it
    /// does to the mission, and the answer; whether the mission changed.
    pub(super) fn change_state<R>(
        &mut self,
        request: R,
        requested: Option<Transition>,
        params: &Params,
        now: Instant,
        effects: &mut Vec<Effect<R>>,
    ) -> bool {
        let from = self.lifecycle;
        let Some(transition) = requested.filter(|t| Transition::available(from).contains(t)) else {
            let allowed: Vec<&str> = (Transition::available(from).iter())
                .map(|t| t.named(from).label)
                .collect();
            let message = format!(
                "no such transition from {}: it allows {allowed:?}",
                from.named().label
            );
            effects.push(Effect::Log(
                Level::Warn,
                format!("~/change_state: {message}"),
            ));
            effects.push(respond_with(request, false, message));
            return false;
        };
        effects.push(Effect::Lifecycle(LifecycleEvent {
            transition: transition.named(from),
            start: from.named(),
            goal: transition.through(),
        }));
        // Configuring checks every parameter; nothing else can fail.
        let refused = match transition {
            Transition::Configure => params.validate().err().map(|e| e.to_string()),
            _ => None,
        };
        let to = match refused {
            Some(_) => from,
            None => transition.goal(),
        };
        effects.push(Effect::Lifecycle(LifecycleEvent {
            transition: transition.outcome(refused.is_none()),
            start: transition.through(),
            goal: to.named(),
        }));
        self.lifecycle = to;
        let changed = match (transition, &refused) {
            (Transition::Activate, _) => {
                // Plan at once; a UAV's silence while inactive does not count towards its
                // loss.
                self.replan_due = Some(now);
                for uav in &mut self.uavs {
                    uav.last_state = uav.last_state.map(|_| now);
                }
                false
            }
            (Transition::Cleanup, _) => self.forget_mission(params),
            _ => {
                self.replan_due = None;
                false
            }
        };
        let succeeded = refused.is_none();
        let message = match refused {
            Some(reason) => {
                effects.push(Effect::Log(
                    Level::Error,
                    format!("configuring failed: {reason}"),
                ));
                format!("configure failed: {reason}")
            }
            None => format!("{} -> {}", from.named().label, to.named().label),
        };
        effects.push(respond_with(request, succeeded, message));
        changed
    }

    /// Forgets every cluster and UAV state (the parameters and `plan_seq` stay); whether
    /// anything was forgotten.
    pub(super) fn forget_mission(&mut self, params: &Params) -> bool {
        let mut changed = self.clusters.clear();
        for uav in &mut self.uavs {
            changed |= uav.mission.accepted() > 0 || uav.lost;
            *uav = UavMission::new(std::mem::take(&mut uav.name), params);
        }
        self.persist.urgent = true;
        changed
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::instance::Cluster;
    use crate::interfaces::messages::ClusterReport;
    use crate::params::{ModelParams, NodeParams};
    use crate::session::lifecycle::{LifecycleState, Named};
    use crate::session::{Input, Planned};

    type Effects = Vec<Effect<u32>>;

    fn report(id: u32) -> Input<u32> {
        let cluster = Cluster {
            id,
            x: 10.0 * f64::from(id),
            y: 0.0,
            node_count: 10,
        };
        Input::Report(ClusterReport::upsert(&cluster, "map"))
    }

    fn change(request: u32, transition: Transition) -> Input<u32> {
        Input::ChangeState(request, Some(transition))
    }

    /// The answer to `request`: whether it succeeded.
    fn answer(effects: &Effects, request: u32) -> bool {
        (effects.iter())
            .find_map(|effect| match effect {
                Effect::Respond(r, response) if *r == request => Some(response.success),
                _ => None,
            })
            .expect("the request is answered")
    }

    /// The transition events, as (transition id, start id, goal id).
    fn events(effects: &Effects) -> Vec<(u8, u8, u8)> {
        (effects.iter())
            .filter_map(|effect| match effect {
                Effect::Lifecycle(e) => Some((e.transition.id, e.start.id, e.goal.id)),
                _ => None,
            })
            .collect()
    }

    fn jobs(effects: &Effects) -> usize {
        (effects.iter())
            .filter(|effect| matches!(effect, Effect::Plan(_)))
            .count()
    }

    #[test]
    fn a_managed_session_takes_reports_and_plans_only_while_active() {
        let params = Params {
            node: NodeParams {
                autostart: false,
                ..NodeParams::default()
            },
            ..Params::default()
        };
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let mut session = Session::new(&params, t0);
        assert_eq!(session.lifecycle_state(), LifecycleState::Unconfigured);
        assert_eq!(jobs(&session.turn([report(1)], &params, t0)), 0);
        assert_eq!(
            session.cluster_count(),
            0,
            "an unconfigured node takes no report"
        );
        let replan = session.turn([Input::Replan(1)], &params, at(1));
        assert!(!answer(&replan, 1), "nor plans");
        assert_eq!((jobs(&replan), session.counts().ignored_inactive), (0, 1));

        let skipped = session.turn([change(2, Transition::Activate)], &params, at(2));
        assert!(!answer(&skipped, 2), "activate needs configure first");
        assert!(events(&skipped).is_empty());

        let configured = session.turn([change(3, Transition::Configure)], &params, at(3));
        assert!(answer(&configured, 3));
        assert_eq!(events(&configured), [(1, 1, 10), (10, 10, 2)]);
        assert_eq!(session.lifecycle_state(), LifecycleState::Inactive);
        let inactive = session.turn([report(2)], &params, at(4));
        assert_eq!((jobs(&inactive), session.cluster_count()), (0, 0));
        assert_eq!(session.counts().ignored_inactive, 2);
        let cleared = session.turn([Input::Clear(4)], &params, at(5));
        assert!(answer(&cleared, 4), "an inactive node takes ~/clear");

        let activated = session.turn([change(5, Transition::Activate)], &params, at(6));
        assert_eq!(events(&activated), [(3, 2, 13), (30, 13, 3)]);
        assert_eq!(jobs(&activated), 1, "an activated node plans at once");
        session.turn([report(3)], &params, at(7));
        assert_eq!(session.cluster_count(), 1, "an active node takes reports");
        let nothing: Option<Input<u32>> = None;
        let debounced = session.turn(nothing, &params, at(7 + params.node.replan_debounce_ms));
        let job = (debounced.into_iter())
            .find_map(|effect| match effect {
                Effect::Plan(job) => Some(job),
                _ => None,
            })
            .expect("the report is planned");

        let deactivated = session.turn([change(6, Transition::Deactivate)], &params, at(300));
        assert_eq!(events(&deactivated), [(4, 3, 14), (40, 14, 2)]);
        let late: Input<u32> = Input::Planned(Planned {
            outcome: crate::plan::FleetPlan::failed(&job.params, &job.instance, "test"),
            job: std::sync::Arc::new(*job),
            improving: None,
        });
        let effects = session.turn([late], &params, at(301));
        assert!(
            !effects.iter().any(|e| matches!(e, Effect::Publish { .. })),
            "a plan finished after deactivating is not published"
        );
        assert_eq!(session.next_turn(&params, at(301)), None);

        let shutdown = session.turn([change(7, Transition::Shutdown)], &params, at(302));
        assert_eq!(events(&shutdown), [(6, 2, 12), (50, 12, 4)]);
        let finalized = session.turn(
            [Input::Clear(8), change(9, Transition::Configure)],
            &params,
            at(303),
        );
        assert!(!answer(&finalized, 8) && !answer(&finalized, 9));
        assert_eq!(session.cluster_count(), 1, "finalized keeps what it had");
    }

    #[test]
    fn configuring_with_a_bad_parameter_fails_by_name_and_cleanup_forgets_the_mission() {
        let bad = Params {
            model: ModelParams {
                speed_mps: -1.0,
                ..ModelParams::default()
            },
            node: NodeParams {
                autostart: false,
                ..NodeParams::default()
            },
            ..Params::default()
        };
        let t0 = Instant::now();
        let mut session = Session::new(&bad, t0);
        let refused = session.turn([change(1, Transition::Configure)], &bad, t0);
        assert!(!answer(&refused, 1));
        assert_eq!(events(&refused), [(1, 1, 10), (11, 10, 1)]);
        let reason = match &refused[refused.len() - 1] {
            Effect::Respond(_, response) => response.message.clone(),
            other => panic!("answered last: {other:?}"),
        };
        assert!(reason.contains("speed_mps"), "{reason}");
        assert_eq!(session.lifecycle_state(), LifecycleState::Unconfigured);

        let params = Params::default();
        let mut session = Session::new(&params, t0);
        session.turn([report(1)], &params, t0);
        assert_eq!(session.cluster_count(), 1);
        session.turn([change(1, Transition::Deactivate)], &params, t0);
        let cleaned = session.turn([change(2, Transition::Cleanup)], &params, t0);
        assert!(answer(&cleaned, 2));
        assert_eq!(events(&cleaned), [(2, 2, 11), (20, 11, 1)]);
        assert!(!session.holds_mission(), "cleanup forgets the mission");
        assert!(
            cleaned.iter().any(|e| matches!(e, Effect::Persist)),
            "in the world state too"
        );
    }

    #[test]
    fn requests_name_transitions_by_label_first_then_by_id() {
        assert_eq!(
            Transition::requested(0, "configure"),
            Some(Transition::Configure)
        );
        assert_eq!(
            Transition::requested(3, "configure"),
            Some(Transition::Configure)
        );
        assert_eq!(Transition::requested(3, ""), Some(Transition::Activate));
        for id in 5..=7 {
            assert_eq!(Transition::requested(id, ""), Some(Transition::Shutdown));
        }
        assert_eq!(Transition::requested(0, ""), None);
        assert_eq!(Transition::requested(1, "reconfigure"), None);
        let from_active: Vec<Named> = (Transition::available(LifecycleState::Active).iter())
            .map(|t| t.named(LifecycleState::Active))
            .collect();
        assert_eq!(
            from_active,
            [
                Named {
                    id: 4,
                    label: "deactivate"
                },
                Named {
                    id: 7,
                    label: "shutdown"
                }
            ]
        );
        for letter in ['C', 'U', 'A', 'D', 'S', 'X'] {
            let transition = Transition::of_letter(letter).expect("a transition's letter");
            assert_eq!(Transition::letter(transition), letter);
        }
        assert_eq!(Transition::of_letter('m'), None);
    }
}
