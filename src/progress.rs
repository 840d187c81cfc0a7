//! What long runs report as they go: the `Observer` a planner or a training reports to, and
//! `Progress`, the observer that draws a bar on stderr for runs that last over a second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Runs shorter than this never show a bar.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// A progress bar from 0 to `total` that appears on stderr once its run has lasted a second.
pub struct Progress {
    bar: ProgressBar,
    started: Instant,
    visible: AtomicBool,
    enabled: bool,
}

impl Progress {
    /// Reports nothing; for tests, libraries and the ROS node.
    pub fn hidden() -> Self {
        Self::with(false, "", 1)
    }

    /// A bar labelled `label` over `total` steps, shown on stderr after a second.
    pub fn stderr(label: &str, total: u64) -> Self {
        Self::with(true, label, total)
    }

    fn with(enabled: bool, label: &str, total: u64) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} eta {eta} {msg}",
            )
            .expect("the template is valid"),
        );
        bar.set_prefix(label.to_owned());
        Self {
            bar,
            started: Instant::now(),
            visible: AtomicBool::new(false),
            enabled,
        }
    }

    fn show_if_slow(&self) {
        if self.enabled
            && !self.visible.load(Ordering::Relaxed)
            && self.started.elapsed() >= SHOW_AFTER
        {
            self.visible.store(true, Ordering::Relaxed);
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }
}

/// What a long run tells as it goes: a phase of so many steps, and how many are done. The
/// planner, the solvers and the training report to one; its methods do nothing unless an
/// implementation says otherwise, so a caller that wants to watch implements only what it
/// needs. `Progress` draws a bar on stderr; `Progress::hidden()` says nothing.
pub trait Observer: Sync {
    /// A new phase of `total` steps, named `label`.
    fn reset(&self, _label: &str, _total: u64) {}
    /// `position` steps of the phase are done.
    fn set_position(&self, _position: u64) {}
    /// `steps` more steps are done.
    fn inc(&self, _steps: u64) {}
    /// What the run is doing now.
    fn set_message(&self, _message: String) {}
    /// The run is over.
    fn finish(&self) {}
}

impl Observer for Progress {
    fn reset(&self, label: &str, total: u64) {
        self.bar.set_prefix(label.to_owned());
        self.bar.set_length(total);
        self.bar.set_position(0);
    }

    fn set_position(&self, position: u64) {
        self.show_if_slow();
        self.bar.set_position(position);
    }

    fn inc(&self, steps: u64) {
        self.show_if_slow();
        self.bar.inc(steps);
    }

    fn set_message(&self, message: String) {
        self.bar.set_message(message);
    }

    fn finish(&self) {
        if self.visible.load(Ordering::Relaxed) {
            self.bar.finish();
        }
    }
}
