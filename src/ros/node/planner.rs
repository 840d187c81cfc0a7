//! The planner thread and its one-slot mailbox: a burst of reports queues at most one job (the
//! newest cluster set wins), and every plan, a failed one included, comes back on a channel
//! that wakes the node's loop. Anytime (`anytime_checkpoints`), a job's improving plans come
//! back as the search finds them, then its final plan; a job posted meanwhile stops the search
//! at its next checkpoint, and the stopped job has no final plan.

use std::ops::ControlFlow;
use std::sync::{Arc, Condvar, Mutex};

use super::NodeError;
use crate::interfaces::plan_input::{KeptPlanner, PlanInput};
use crate::plan::{FleetPlan, Plan};
pub use crate::session::Planned;

/// A planning job: what to plan (for one UAV or a fleet) and with which parameters.
pub type Job = PlanInput;

/// The one-slot mailbox between the node's loop and the planner thread.
#[derive(Default)]
pub struct Mailbox {
    slot: Mutex<(Option<Job>, bool)>,
    wake: Condvar,
}

impl Mailbox {
    /// Replaces any job not yet taken.
    pub(crate) fn post(&self, job: Job) {
        self.slot.lock().expect("mailbox lock").0 = Some(job);
        self.wake.notify_one();
    }

    pub fn close(&self) {
        self.slot.lock().expect("mailbox lock").1 = true;
        self.wake.notify_one();
    }

    /// The next job, or `None` once closed.
    fn take(&self) -> Option<Job> {
        let mut slot = self.slot.lock().expect("mailbox lock");
        loop {
            if let Some(job) = slot.0.take() {
                return Some(job);
            }
            if slot.1 {
                return None;
            }
            slot = self.wake.wait(slot).expect("mailbox lock");
        }
    }

    /// Whether a job waits, or the mailbox closed: the job being planned is no longer wanted.
    fn superseded(&self) -> bool {
        let slot = self.slot.lock().expect("mailbox lock");
        slot.0.is_some() || slot.1
    }
}

/// Starts the planner thread; it plans every job posted to `mailbox` until the mailbox closes,
/// and sends each plan on the returned channel.
pub fn spawn(
    mailbox: Arc<Mailbox>,
) -> Result<
    (
        std::thread::JoinHandle<()>,
        smol::channel::Receiver<Planned>,
    ),
    NodeError,
> {
    let (plans_tx, plans_rx) = smol::channel::unbounded();
    let thread = std::thread::Builder::new()
        .name("planner".into())
        .spawn(move || {
            let mut planner = KeptPlanner::default();
            while let Some(job) = mailbox.take() {
                let job = Arc::new(job);
                let mut improving = 0;
                // The search goes on while its improving plans are wanted: the node's loop is
                // there to take them, and no newer job waits.
                let mut stopped = false;
                let mut on_improving = |plan: Option<Plan>| {
                    if let Some(plan) = plan {
                        let planned = Planned {
                            job: Arc::clone(&job),
                            outcome: FleetPlan::of_one(String::new(), plan),
                            improving: Some(improving),
                        };
                        improving += 1;
                        stopped = plans_tx.send_blocking(planned).is_err();
                    }
                    stopped |= mailbox.superseded();
                    match stopped {
                        true => ControlFlow::Break(()),
                        false => ControlFlow::Continue(()),
                    }
                };
                // Every failure, a solver's panic included, comes back as a `failed` plan.
                let outcome = planner.plan_anytime(&job, Some(&mut on_improving));
                if stopped {
                    continue;
                }
                let planned = Planned {
                    job,
                    outcome,
                    improving: None,
                };
                if plans_tx.send_blocking(planned).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| NodeError::PlannerStopped(format!("cannot start it: {e}")))?;
    Ok((thread, plans_rx))
}

/// Every plan the planner thread has finished; an error once that thread is gone (after the
/// plans it sent before it went), so that the node exits and a launcher can restart it.
pub(crate) fn finished_plans(
    plans: &smol::channel::Receiver<Planned>,
) -> Result<Vec<Planned>, NodeError> {
    let mut finished = Vec::new();
    loop {
        match plans.try_recv() {
            Ok(done) => finished.push(done),
            Err(smol::channel::TryRecvError::Empty) => return Ok(finished),
            Err(smol::channel::TryRecvError::Closed) if finished.is_empty() => {
                return Err(planner_gone())
            }
            Err(smol::channel::TryRecvError::Closed) => return Ok(finished),
        }
    }
}

/// The error that ends the node when the planner thread has ended.
pub(crate) fn planner_gone() -> NodeError {
    NodeError::PlannerStopped(
        "it ended unexpectedly; exiting so that a launcher can restart the node".to_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::{Instance, PlanarPoint};
    use crate::params::Params;

    #[test]
    fn a_vanished_planner_thread_is_an_error_after_its_last_plans() {
        let (sender, receiver) = smol::channel::unbounded();
        let instance = Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: Vec::new(),
            uav: None,
            uavs: None,
        };
        let params = Params::default();
        let plan = Plan::failed("ls", &instance, &params, "test");
        sender
            .send_blocking(Planned {
                job: Arc::new(Job {
                    instance,
                    params,
                    uav_states: vec![None],
                    lost: Vec::new(),
                }),
                outcome: FleetPlan::of_one(String::new(), plan),
                improving: None,
            })
            .unwrap();
        assert_eq!(finished_plans(&receiver).unwrap().len(), 1);
        assert_eq!(
            finished_plans(&receiver).unwrap().len(),
            0,
            "alive, nothing new"
        );
        drop(sender);
        let err = finished_plans(&receiver).unwrap_err();
        assert!(matches!(err, NodeError::PlannerStopped(_)), "{err}");
    }

    #[test]
    fn the_mailbox_keeps_only_the_newest_job() {
        let mailbox = Mailbox::default();
        let job = |x: f64| Job {
            instance: Instance {
                datum: None,
                start: PlanarPoint { x, y: 0.0 },
                clusters: Vec::new(),
                uav: None,
                uavs: None,
            },
            params: Params::default(),
            uav_states: vec![None],
            lost: Vec::new(),
        };
        mailbox.post(job(1.0));
        mailbox.post(job(2.0));
        assert!(
            mailbox.superseded(),
            "a job waits: the one being planned is stale"
        );
        assert_eq!(mailbox.take().unwrap().instance.start.x, 2.0);
        assert!(!mailbox.superseded());
        mailbox.close();
        assert!(mailbox.superseded(), "closed: the node is stopping");
        assert!(mailbox.take().is_none());
    }
}
