//! What wakes the node's loop (`Event`), and where it comes from: the next of the node's DDS
//! inboxes, service servers, the planner's finished plans and the deadline (`next_event`), and
//! everything already waiting (`drain`).

use std::future::Future;
use std::pin::Pin;
use std::task::Poll;
use std::time::Instant;

use ros2_client::service::RmwRequestId;

use super::dds::{self, Dds, Inbox};
use super::lifecycle::LifecycleCall;
pub(super) use super::undecodable::Undecodable;
use crate::interfaces::messages::{BatteryState, ClusterReport, UavState};
use crate::session::Planned;
#[cfg(feature = "px4")]
use {super::dds::UavTopics, crate::px4::Telemetry};

/// What wakes the loop.
pub(super) enum Event {
    Report(ClusterReport),
    /// A state of the node's UAV number `.0`.
    State(usize, UavState),
    /// A battery report of the node's UAV number `.0`.
    Battery(usize, BatteryState),
    /// A sample that failed to decode (the reader has moved past it).
    Undecodable(Undecodable),
    Replan(RmwRequestId),
    Clear(RmwRequestId),
    Lifecycle(LifecycleCall),
    Planned(Box<Planned>),
    /// A sample from a UAV's PX4.
    #[cfg(feature = "px4")]
    Px4(Heard),
    PlannerGone,
    /// A deadline passed, or nothing happened for `SHUTDOWN_CHECK`.
    Tick,
}

/// The next event, or `Tick` at `deadline`. Each source is awaited without taking anything
/// from the others, so whatever is not returned stays queued for the next call.
pub(super) async fn next_event(
    dds: &Dds,
    plans: &smol::channel::Receiver<Planned>,
    deadline: Instant,
) -> Event {
    use smol::future::race;
    let report = async {
        match dds.reports.next().await {
            Ok(report) => Event::Report(report),
            Err(reason) => Event::Undecodable(dds.reports.undecodable(reason)),
        }
    };
    let state = async {
        match next_from_uavs(&dds.uavs, |uav| &uav.states).await {
            (k, Ok(state)) => Event::State(k, state),
            (k, Err(reason)) => Event::Undecodable(dds.uavs[k].states.undecodable(reason)),
        }
    };
    let battery = async {
        match next_from_uavs(&dds.uavs, |uav| &uav.batteries).await {
            (k, Ok(battery)) => Event::Battery(k, battery),
            (k, Err(reason)) => Event::Undecodable(dds.uavs[k].batteries.undecodable(reason)),
        }
    };
    let replan = async {
        match dds.replan.next_request().await {
            Ok((id, _)) => Event::Replan(id),
            Err(unreadable) => Event::Undecodable(unreadable),
        }
    };
    let clear = async {
        match dds.clear.next_request().await {
            Ok((id, _)) => Event::Clear(id),
            Err(unreadable) => Event::Undecodable(unreadable),
        }
    };
    let lifecycle = async {
        match dds.lifecycle.next_call().await {
            Ok(call) => Event::Lifecycle(call),
            Err(unreadable) => Event::Undecodable(unreadable),
        }
    };
    let planned = async {
        match plans.recv().await {
            Ok(planned) => Event::Planned(Box::new(planned)),
            Err(_) => Event::PlannerGone,
        }
    };
    let tick = async {
        smol::Timer::at(deadline).await;
        Event::Tick
    };
    #[cfg(feature = "px4")]
    let tick = race(async { Event::Px4(next_telemetry(&dds.uavs).await) }, tick);
    race(
        report,
        race(
            state,
            race(
                battery,
                race(replan, race(clear, race(lifecycle, race(planned, tick)))),
            ),
        ),
    )
    .await
}

/// The next sample any of `uavs` sends on the inbox `of` picks (or the reason it failed to
/// decode), and whose it is.
async fn next_from_uavs<M>(
    uavs: &[dds::UavTopics],
    of: fn(&dds::UavTopics) -> &Inbox<M>,
) -> (usize, Result<M, String>)
where
    M: serde::de::DeserializeOwned + 'static,
{
    type Pending<'a, M> = Pin<Box<dyn Future<Output = (usize, Result<M, String>)> + 'a>>;
    let pending: Vec<Pending<'_, M>> = uavs
        .iter()
        .enumerate()
        .map(|(k, uav)| -> Pending<'_, M> { Box::pin(async move { (k, of(uav).next().await) }) })
        .collect();
    first_ready(pending).await
}

/// What the first of `pending` to be ready gives; the others stay unpolled until the next call
/// (each awaits a source without taking from it before it is ready).
async fn first_ready<T>(mut pending: Vec<Pin<Box<dyn Future<Output = T> + '_>>>) -> T {
    std::future::poll_fn(|cx| {
        pending
            .iter_mut()
            .find_map(|future| match future.as_mut().poll(cx) {
                Poll::Ready(ready) => Some(ready),
                Poll::Pending => None,
            })
            .map_or(Poll::Pending, Poll::Ready)
    })
    .await
}

/// Every sample waiting in `inbox`; one that fails to decode is handed to `skipped` and the
/// drain goes on past it.
pub(super) fn drain<M>(inbox: &Inbox<M>, mut skipped: impl FnMut(Undecodable)) -> Vec<M>
where
    M: serde::de::DeserializeOwned + 'static,
{
    let mut samples = Vec::new();
    loop {
        match inbox.take() {
            Ok(Some(sample)) => samples.push(sample),
            Ok(None) => return samples,
            Err(reason) => skipped(inbox.undecodable(reason)),
        }
    }
}

/// A telemetry sample of UAV `.0`'s PX4, or why one failed to decode (and on which inbox).
#[cfg(feature = "px4")]
pub(super) type Heard = (usize, Result<Telemetry, Undecodable>);

#[cfg(feature = "px4")]
fn heard<M>(
    k: usize,
    inbox: &Inbox<M>,
    sample: Result<M, String>,
    wrap: fn(M) -> Telemetry,
) -> Heard {
    match sample {
        Ok(message) => (k, Ok(wrap(message))),
        Err(reason) => (k, Err(inbox.undecodable(reason))),
    }
}

/// The next telemetry sample from any UAV's PX4.
#[cfg(feature = "px4")]
pub(super) async fn next_telemetry(uavs: &[UavTopics]) -> Heard {
    type Pending<'a> = Pin<Box<dyn Future<Output = Heard> + 'a>>;
    let mut pending: Vec<Pending<'_>> = Vec::new();
    for (k, uav) in uavs.iter().enumerate() {
        let Some(px4) = uav.px4.as_ref() else {
            continue;
        };
        pending.push(Box::pin(async move {
            heard(
                k,
                &px4.position,
                px4.position.next().await,
                Telemetry::Position,
            )
        }));
        pending.push(Box::pin(async move {
            heard(k, &px4.status, px4.status.next().await, Telemetry::Status)
        }));
        pending.push(Box::pin(async move {
            heard(
                k,
                &px4.battery,
                px4.battery.next().await,
                Telemetry::Battery,
            )
        }));
        pending.push(Box::pin(async move {
            heard(
                k,
                &px4.land_detected,
                px4.land_detected.next().await,
                Telemetry::LandDetected,
            )
        }));
        pending.push(Box::pin(async move {
            heard(k, &px4.ack, px4.ack.next().await, Telemetry::Ack)
        }));
    }
    first_ready(pending).await
}

/// Every telemetry sample waiting, from every UAV's PX4, oldest topic first.
#[cfg(feature = "px4")]
pub(super) fn drain_telemetry(uavs: &[UavTopics]) -> Vec<Heard> {
    fn drain_into<M>(k: usize, inbox: &Inbox<M>, wrap: fn(M) -> Telemetry, into: &mut Vec<Heard>)
    where
        M: serde::de::DeserializeOwned + 'static,
    {
        let mut skipped = Vec::new();
        let samples = drain(inbox, |undecodable| skipped.push(undecodable));
        into.extend(samples.into_iter().map(|message| (k, Ok(wrap(message)))));
        into.extend(skipped.into_iter().map(|undecodable| (k, Err(undecodable))));
    }
    let mut samples = Vec::new();
    for (k, uav) in uavs.iter().enumerate() {
        if let Some(px4) = uav.px4.as_ref() {
            drain_into(k, &px4.ack, Telemetry::Ack, &mut samples);
            drain_into(k, &px4.status, Telemetry::Status, &mut samples);
            drain_into(k, &px4.land_detected, Telemetry::LandDetected, &mut samples);
            drain_into(k, &px4.battery, Telemetry::Battery, &mut samples);
            drain_into(k, &px4.position, Telemetry::Position, &mut samples);
        }
    }
    samples
}
