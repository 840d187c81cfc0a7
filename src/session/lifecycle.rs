//! The managed-node lifecycle (ROS 2's `lifecycle_msgs`, as `rclcpp_lifecycle` runs it): the
//! primary state the session is in, the transitions each allows, and what a transition does to
//! the mission (`transitions`). What each state accepts is decided in `Session::turn`: only `active` takes
//! reports and states, plans and publishes; `unconfigured` and `inactive` keep the mission (and
//! take `~/clear` and parameters); `finalized` takes nothing.

/// A primary state of a managed node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LifecycleState {
    Unconfigured,
    Inactive,
    Active,
    Finalized,
}

/// A state or transition as `lifecycle_msgs` names it: its id and label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Named {
    pub id: u8,
    pub label: &'static str,
}

impl LifecycleState {
    /// Every primary state, in `lifecycle_msgs/State`'s order.
    pub const ALL: [LifecycleState; 4] = [
        LifecycleState::Unconfigured,
        LifecycleState::Inactive,
        LifecycleState::Active,
        LifecycleState::Finalized,
    ];

    /// Its `lifecycle_msgs/State` id and label.
    pub fn named(self) -> Named {
        let (id, label) = match self {
            LifecycleState::Unconfigured => (1, "unconfigured"),
            LifecycleState::Inactive => (2, "inactive"),
            LifecycleState::Active => (3, "active"),
            LifecycleState::Finalized => (4, "finalized"),
        };
        Named { id, label }
    }
}

/// A transition a `~/change_state` request asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Transition {
    Configure,
    Cleanup,
    Activate,
    Deactivate,
    Shutdown,
}

impl Transition {
    /// The transitions `state` allows, in rcl's order.
    pub fn available(state: LifecycleState) -> &'static [Transition] {
        use Transition::*;
        match state {
            LifecycleState::Unconfigured => &[Configure, Shutdown],
            LifecycleState::Inactive => &[Cleanup, Activate, Shutdown],
            LifecycleState::Active => &[Deactivate, Shutdown],
            LifecycleState::Finalized => &[],
        }
    }

    /// The transition a `lifecycle_msgs/Transition` names: by its label when it has one (as
    /// `rclcpp_lifecycle` does: `ros2 service call` leaves the id 0), else by its id, any of
    /// the three shutdown ids meaning shutdown; `None` for one that is no request.
    pub(crate) fn requested(id: u8, label: &str) -> Option<Transition> {
        use Transition::*;
        match (label, id) {
            ("configure", _) | ("", 1) => Some(Configure),
            ("cleanup", _) | ("", 2) => Some(Cleanup),
            ("activate", _) | ("", 3) => Some(Activate),
            ("deactivate", _) | ("", 4) => Some(Deactivate),
            ("shutdown", _) | ("", 5..=7) => Some(Shutdown),
            _ => None,
        }
    }

    /// Its id and label leaving `from` (shutdown's id depends on the state it leaves).
    pub fn named(self, from: LifecycleState) -> Named {
        let (id, label) = match self {
            Transition::Configure => (1, "configure"),
            Transition::Cleanup => (2, "cleanup"),
            Transition::Activate => (3, "activate"),
            Transition::Deactivate => (4, "deactivate"),
            Transition::Shutdown => match from {
                LifecycleState::Unconfigured => (5, "shutdown"),
                LifecycleState::Inactive => (6, "shutdown"),
                _ => (7, "shutdown"),
            },
        };
        Named { id, label }
    }

    /// The transition state it passes through (`lifecycle_msgs/State` 10-14).
    pub fn through(self) -> Named {
        let (id, label) = match self {
            Transition::Configure => (10, "configuring"),
            Transition::Cleanup => (11, "cleaningup"),
            Transition::Shutdown => (12, "shuttingdown"),
            Transition::Activate => (13, "activating"),
            Transition::Deactivate => (14, "deactivating"),
        };
        Named { id, label }
    }

    /// The primary state it ends in when it succeeds.
    pub(crate) fn goal(self) -> LifecycleState {
        match self {
            Transition::Configure | Transition::Deactivate => LifecycleState::Inactive,
            Transition::Cleanup => LifecycleState::Unconfigured,
            Transition::Activate => LifecycleState::Active,
            Transition::Shutdown => LifecycleState::Finalized,
        }
    }

    /// The transition from its transition state back to a primary one (`ON_*_SUCCESS` or
    /// `ON_*_FAILURE`).
    pub(super) fn outcome(self, succeeded: bool) -> Named {
        let success = match self {
            Transition::Configure => 10,
            Transition::Cleanup => 20,
            Transition::Activate => 30,
            Transition::Deactivate => 40,
            Transition::Shutdown => 50,
        };
        match succeeded {
            true => Named {
                id: success,
                label: "transition_success",
            },
            false => Named {
                id: success + 1,
                label: "transition_failure",
            },
        }
    }

    /// Its letter in a recorded turn.
    pub(super) fn letter(requested: Option<Transition>) -> char {
        match requested {
            Some(Transition::Configure) => 'C',
            Some(Transition::Cleanup) => 'U',
            Some(Transition::Activate) => 'A',
            Some(Transition::Deactivate) => 'D',
            Some(Transition::Shutdown) => 'S',
            None => 'X',
        }
    }

    /// The transition a recorded letter stands for (`letter`'s inverse).
    pub(crate) fn of_letter(letter: char) -> Option<Option<Transition>> {
        use Transition::*;
        [Configure, Cleanup, Activate, Deactivate, Shutdown]
            .into_iter()
            .map(Some)
            .chain([None])
            .find(|&t| Transition::letter(t) == letter)
    }
}

/// One step of a transition, for `~/transition_event`: the transition taken, from which state
/// to which.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LifecycleEvent {
    pub transition: Named,
    pub start: Named,
    pub goal: Named,
}
