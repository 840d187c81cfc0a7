//! The session's rules with a made-up clock: no DDS, no threads, no sleeping.

use std::collections::BTreeMap;
use std::sync::Arc;

use proptest::prelude::*;

use super::*;
use crate::instance::Cluster;
use crate::interfaces::messages::{Header, Point, Time};
use crate::params::{NodeParams, PlannerParams};
use crate::plan::fleet::FleetPlan;

/// Service requests are numbered in these tests.
type Effects = Vec<Effect<u32>>;

/// A turn with no input: a timer woke the node.
const NOTHING: Option<Input<u32>> = None;

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn header(stamp_ms: u64) -> Header {
    Header {
        stamp: Time {
            sec: (stamp_ms / 1000) as i32,
            nanosec: (stamp_ms % 1000) as u32 * 1_000_000,
        },
        frame_id: "map".into(),
    }
}

fn report(id: u32, x: f64, y: f64) -> Input<u32> {
    let cluster = Cluster {
        id,
        x,
        y,
        node_count: 10,
    };
    Input::Report(ClusterReport {
        header: header(0),
        ..ClusterReport::upsert(&cluster, "map")
    })
}

fn state(uav: usize, stamp_ms: u64, x: f64, collected: &[u32]) -> Input<u32> {
    Input::State {
        uav,
        state: UavState {
            header: header(stamp_ms),
            position: Point { x, y: 0.0, z: 0.0 },
            collected_cluster_ids: collected.to_vec(),
            energy_remaining_j: f64::NAN,
            ..UavState::default()
        },
    }
}

fn battery(uav: usize, percentage: f32) -> Input<u32> {
    Input::Battery {
        uav,
        battery: BatteryState {
            header: header(0),
            percentage,
            present: true,
            voltage: f32::NAN,
            charge: f32::NAN,
            ..BatteryState::default()
        },
    }
}

fn jobs(effects: &Effects) -> Vec<&PlanInput> {
    (effects.iter())
        .filter_map(|effect| match effect {
            Effect::Plan(job) => Some(job.as_ref()),
            _ => None,
        })
        .collect()
}

fn cluster_ids(job: &PlanInput) -> Vec<u32> {
    job.instance.clusters.iter().map(|c| c.id).collect()
}

/// The planner's answer to `job` (a failed plan: these tests look at the session, not the
/// plan).
fn finished(job: &PlanInput) -> Input<u32> {
    let outcome = FleetPlan::failed(&job.params, &job.instance, "test");
    Input::Planned(Planned {
        job: Arc::new(job.clone()),
        outcome,
        improving: None,
    })
}

fn persists(effects: &Effects) -> usize {
    (effects.iter())
        .filter(|effect| matches!(effect, Effect::Persist))
        .count()
}

fn logs(effects: &Effects, level: Level) -> Vec<&str> {
    (effects.iter())
        .filter_map(|effect| match effect {
            Effect::Log(l, text) if *l == level => Some(text.as_str()),
            _ => None,
        })
        .collect()
}

#[test]
fn the_first_turn_plans_at_once_and_a_burst_of_reports_waits_for_the_debounce() {
    let params = Params::default();
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    let first = session.turn(NOTHING, &params, t0);
    assert_eq!(
        jobs(&first).len(),
        1,
        "late joiners learn the empty state at once"
    );
    assert!(jobs(&first)[0].instance.clusters.is_empty());

    let burst = session.turn([report(1, 10.0, 0.0)], &params, t0 + ms(10));
    assert!(jobs(&burst).is_empty(), "the debounce gathers the burst");
    assert_eq!(persists(&burst), 1, "an accepted report is written at once");
    assert_eq!(
        session.next_turn(&params, t0 + ms(10)),
        Some(t0 + ms(210)),
        "the loop wakes up when the debounce ends"
    );
    let more = session.turn([report(2, 20.0, 0.0)], &params, t0 + ms(100));
    assert!(
        jobs(&more).is_empty(),
        "a later report does not push the deadline"
    );
    assert!(jobs(&session.turn(NOTHING, &params, t0 + ms(209))).is_empty());
    let due = session.turn(NOTHING, &params, t0 + ms(210));
    assert_eq!(cluster_ids(jobs(&due)[0]), [1, 2]);
    let idle = session.next_turn(&params, t0 + ms(210));
    assert_eq!(idle, None, "nothing left to wake for");

    let sampling = Params {
        planner: PlannerParams {
            strategy: crate::params::Strategy::Sampling,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let set = session.turn([Input::ParamsSet], &sampling, t0 + ms(300));
    assert_eq!(
        persists(&set),
        1,
        "parameters set at run time are kept at once"
    );
    assert!(jobs(&set).is_empty(), "and planned after the debounce");
    let replanned = session.turn(NOTHING, &sampling, t0 + ms(500));
    assert_eq!(
        jobs(&replanned)[0].params.planner.strategy,
        sampling.planner.strategy
    );
}

#[test]
fn replan_answers_and_plans_at_once_and_clear_forgets_the_mission_but_not_plan_seq() {
    let params = Params::default();
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    let first = session.turn([report(1, 10.0, 0.0)], &params, t0);
    let job = jobs(&first)[0].clone();
    session.turn([finished(&job)], &params, t0 + ms(1));

    let replan = session.turn([Input::Replan(7)], &params, t0 + ms(2));
    match &replan[0] {
        Effect::Respond(7, response) => assert_eq!(response.message, "replanning 1 clusters"),
        other => panic!("the request is answered first: {other:?}"),
    }
    assert_eq!(
        cluster_ids(jobs(&replan)[0]),
        [1],
        "no debounce for ~/replan"
    );

    let cleared = session.turn([Input::Clear(8)], &params, t0 + ms(3));
    assert!(matches!(&cleared[0], Effect::Respond(8, r) if r.message == "cleared 1 clusters"));
    assert_eq!(persists(&cleared), 1, "the world state forgets it too");
    assert!(!session.holds_mission());
    assert!(session.world_state(t0).clusters.is_empty());
    assert_eq!(session.world_state(t0).plan_seq, 1, "plan_seq stays");
}

#[test]
fn plan_seq_rises_and_the_world_state_is_written_before_each_plan_is_published() {
    let params = Params::default();
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    let job = jobs(&session.turn(NOTHING, &params, t0))[0].clone();
    let mut seqs = Vec::new();
    for i in 0..3 {
        let effects = session.turn([finished(&job)], &params, t0 + ms(i));
        let persist = effects.iter().position(|e| matches!(e, Effect::Persist));
        let publish = effects
            .iter()
            .position(|e| matches!(e, Effect::Publish { .. }));
        assert!(
            persist.unwrap() < publish.unwrap(),
            "durable before it is published"
        );
        assert_eq!(
            logs(&effects, Level::Error),
            [format!("plan {} failed: test", i + 1)]
        );
        seqs.extend(effects.iter().filter_map(|e| match e {
            Effect::Publish { plan_seq, .. } => Some(*plan_seq),
            _ => None,
        }));
    }
    assert_eq!(seqs, [1, 2, 3]);

    let off = Params {
        node: NodeParams {
            state_enabled: false,
            ..NodeParams::default()
        },
        ..Params::default()
    };
    let mut session = Session::new(&off, t0);
    let effects = session.turn([report(1, 1.0, 1.0), finished(&job)], &off, t0);
    assert_eq!(
        persists(&effects),
        0,
        "state_enabled false: nothing is written"
    );
}

#[test]
fn a_moving_state_stream_is_written_once_a_period_and_a_collection_at_once() {
    let params = Params::default();
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    session.turn([report(1, 100.0, 0.0)], &params, t0);
    let first = session.turn([state(0, 0, 0.0, &[])], &params, t0);
    assert_eq!(
        persists(&first),
        1,
        "the first state changes the plan: at once"
    );
    let (mut writes, mut replans) = (0, 0);
    // 100 Hz for 3 s.
    for i in 1..=300 {
        let effects = session.turn([state(0, i * 10, i as f64, &[])], &params, t0 + ms(i * 10));
        writes += persists(&effects);
        replans += jobs(&effects).len();
    }
    assert_eq!(
        replans, 1,
        "the first state's, after the debounce; moving ones do not replan"
    );
    assert_eq!(writes, 3, "once a second");
    assert!(!session.persist_pending());
    session.turn([state(0, 3_005, 300.5, &[])], &params, t0 + ms(3_005));
    assert!(
        session.persist_pending(),
        "a clean stop writes the newest position"
    );
    let collected = session.turn([state(0, 3_010, 100.0, &[1])], &params, t0 + ms(3_010));
    assert_eq!(persists(&collected), 1, "a collection is written at once");
}

#[test]
fn a_silent_fleet_uav_is_lost_after_the_timeout_and_planned_again_when_it_reports() {
    let params = Params {
        node: NodeParams {
            fleet: vec!["uav_1".into(), "uav_2".into()],
            fleet_state_timeout_s: 2.0,
            ..NodeParams::default()
        },
        ..Params::default()
    };
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    session.turn(
        [
            report(1, 100.0, 0.0),
            state(0, 0, 0.0, &[]),
            state(1, 0, 0.0, &[]),
        ],
        &params,
        t0,
    );
    assert_eq!(
        session.next_turn(&params, t0 + ms(300)),
        Some(t0 + ms(2_000))
    );
    session.turn([state(0, 1_000, 1.0, &[])], &params, t0 + ms(1_000));
    let lost = session.turn(NOTHING, &params, t0 + ms(2_000));
    assert_eq!(
        logs(&lost, Level::Warn),
        ["no uav_state from uav_2 for 2 s: its clusters go to the other UAVs"]
    );
    let replanned = session.turn(NOTHING, &params, t0 + ms(2_200));
    let job = jobs(&replanned)[0];
    assert_eq!(job.instance.uavs.as_ref().unwrap().len(), 1);
    assert_eq!(
        job.lost.len(),
        1,
        "uav_2's plan says why it has no waypoints"
    );

    let back = session.turn([state(1, 2_300, 2.0, &[])], &params, t0 + ms(2_300));
    assert_eq!(
        logs(&back, Level::Info),
        ["uav_2 reports again: replanning with it"]
    );
    let job = jobs(&session.turn(NOTHING, &params, t0 + ms(2_500)))[0].clone();
    assert_eq!((job.instance.uavs.unwrap().len(), job.lost.len()), (2, 0));

    // Both silent: nobody is lost (the clusters stay where they are), and the loop does not
    // spin on a deadline in the past.
    let later = t0 + ms(10_000);
    session.turn(NOTHING, &params, later);
    assert!(session
        .next_turn(&params, later)
        .is_none_or(|at| at > later));
    session.turn(NOTHING, &params, later + ms(500));
    assert_eq!(session.next_turn(&params, later + ms(500)), None);
}

#[test]
fn a_battery_replans_on_its_first_level_and_once_it_moved_by_the_fraction() {
    let params = Params {
        node: NodeParams {
            battery_capacity_j: 100_000.0,
            battery_replan_fraction: 0.05,
            ..NodeParams::default()
        },
        ..Params::default()
    };
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    session.turn(NOTHING, &params, t0);
    let debounce = ms(params.node.replan_debounce_ms);
    let mut replans_at = |percentage: f32, at: Instant| {
        session.turn([battery(0, percentage)], &params, at);
        !jobs(&session.turn(NOTHING, &params, at + debounce)).is_empty()
    };
    assert!(replans_at(0.90, t0 + ms(1_000)), "the first level");
    assert!(
        !replans_at(0.88, t0 + ms(2_000)),
        "2 % of the capacity: not yet"
    );
    assert!(replans_at(0.84, t0 + ms(3_000)), "6 % since the last plan");
    let bad = session.turn([battery(0, 1.5)], &params, t0 + ms(4_000));
    assert!(logs(&bad, Level::Warn)[0].contains("percentage"), "{bad:?}");
    assert_eq!(session.counts().batteries_dropped, 1);
}

#[test]
fn a_restored_session_plans_what_was_not_collected_above_the_old_plan_seq() {
    let params = Params::default();
    let t0 = Instant::now();
    let mut session = Session::new(&params, t0);
    let effects = session.turn(
        [
            report(1, 100.0, 0.0),
            report(2, 200.0, 0.0),
            state(0, 0, 5.0, &[]),
        ],
        &params,
        t0,
    );
    let job = jobs(&effects)[0].clone();
    session.turn(
        [finished(&job), state(0, 10, 100.0, &[1])],
        &params,
        t0 + ms(10),
    );
    let written = session.world_state(t0 + ms(20));

    let t1 = t0 + ms(60_000);
    let mut restarted = Session::new(&params, t1);
    assert!(restarted.restore(written, t1).is_empty());
    let first = restarted.turn(NOTHING, &params, t1);
    assert_eq!(cluster_ids(jobs(&first)[0]), [2], "cluster 1 was collected");
    let published = restarted.turn([finished(jobs(&first)[0])], &params, t1);
    assert!(published
        .iter()
        .any(|e| matches!(e, Effect::Publish { plan_seq: 2, .. })));
    let older = restarted.turn([state(0, 5, 1.0, &[])], &params, t1);
    assert!(logs(&older, Level::Warn)[0].contains("older"), "{older:?}");
}

/// What a random operator, UAV and planner do between two turns.
#[derive(Debug, Clone)]
enum Step {
    Report {
        id: u32,
        x: f64,
    },
    Remove {
        id: u32,
    },
    Moved,
    Replan,
    Clear,
    /// The planner finishes the newest job it was given.
    Finish,
    Wait {
        ms: u64,
    },
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        4 => (0u32..20, -500.0..500.0f64).prop_map(|(id, x)| Step::Report { id, x }),
        1 => (0u32..20).prop_map(|id| Step::Remove { id }),
        2 => Just(Step::Moved),
        1 => Just(Step::Replan),
        1 => Just(Step::Clear),
        3 => Just(Step::Finish),
        4 => (0u64..500).prop_map(|ms| Step::Wait { ms }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Over any sequence of inputs: every job holds exactly the clusters accepted and not
    /// removed or cleared since (with their newest positions); `plan_seq` rises by one per
    /// published plan; the world state is written before every publication; a change is
    /// planned within the debounce; the session always knows when it must be called again
    /// while a change waits.
    #[test]
    fn every_job_holds_what_was_accepted_and_plan_seq_rises(steps in prop::collection::vec(step(), 1..80)) {
        let params = Params::default();
        let debounce = ms(params.node.replan_debounce_ms);
        let t0 = Instant::now();
        let mut now = t0;
        let mut session = Session::new(&params, now);
        let mut expected: BTreeMap<u32, f64> = BTreeMap::new();
        let mut newest_job: Option<PlanInput> = None;
        let mut last_seq = 0;
        let mut stamp_ms = 0;
        let mut waiting_since: Option<Instant> = None;
        for step in steps {
            let mut request = 0;
            let input = match step {
                Step::Report { id, x } => {
                    expected.insert(id, x);
                    Some(report(id, x, 0.0))
                }
                Step::Remove { id } => {
                    expected.remove(&id);
                    Some(Input::Report(ClusterReport {
                        action: ClusterReport::ACTION_REMOVE,
                        ..match report(id, 0.0, 0.0) { Input::Report(r) => r, _ => unreachable!() }
                    }))
                }
                Step::Moved => {
                    stamp_ms += 10;
                    Some(state(0, stamp_ms, stamp_ms as f64 * 1e-3, &[]))
                }
                Step::Replan => { request += 1; Some(Input::Replan(request)) }
                Step::Clear => { expected.clear(); request += 1; Some(Input::Clear(request)) }
                Step::Finish => newest_job.as_ref().map(finished),
                Step::Wait { ms: wait } => { now += ms(wait); None }
            };
            let effects = session.turn(input, &params, now);
            let mut persisted = false;
            for effect in &effects {
                match effect {
                    Effect::Persist => persisted = true,
                    Effect::Publish { plan_seq, .. } => {
                        prop_assert!(persisted, "written before plan {plan_seq} is published");
                        prop_assert_eq!(*plan_seq, last_seq + 1);
                        last_seq = *plan_seq;
                    }
                    Effect::Plan(job) => {
                        let planned: BTreeMap<u32, f64> =
                            job.instance.clusters.iter().map(|c| (c.id, c.x)).collect();
                        prop_assert_eq!(&planned, &expected);
                        newest_job = Some(job.as_ref().clone());
                        waiting_since = None;
                    }
                    _ => {}
                }
            }
            let planned_now = !jobs(&effects).is_empty();
            let cluster_change = !planned_now
                && newest_job.as_ref().is_some_and(|job| {
                    let planned: BTreeMap<u32, f64> =
                        job.instance.clusters.iter().map(|c| (c.id, c.x)).collect();
                    planned != expected
                });
            if cluster_change {
                let since = *waiting_since.get_or_insert(now);
                prop_assert!(now < since + debounce, "a change waits at most the debounce");
                let next = session.next_turn(&params, now);
                prop_assert!(next.is_some_and(|at| at <= since + debounce), "{next:?}");
            }
        }
    }
}
