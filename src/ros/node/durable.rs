//! The node's world state on disk (`session::world_state`): where it lives, what a starting
//! node takes back from it, and writing it again whenever the node has accepted something, so
//! that a restart (a crash, `kill -9`, a launcher's respawn) loses nothing a plan depends on.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ros2_client::log::LogLevel;
use ros2_client::{rosout, Node};

use super::NodeSetup;
use crate::session::world_state::{self, WorldState};

/// What start-up found, to say on `/rosout` and `/diagnostics` once the node exists.
pub struct Restored {
    /// Info; warn when a state file exists but could not be read.
    level: LogLevel,
    /// The state to go on from; `None`: start empty.
    pub state: Option<WorldState>,
    /// One line: what was restored and from when, or why nothing was.
    pub summary: String,
    /// Further lines: a file moved aside, parameters or clusters that no longer fit.
    pub warnings: Vec<String>,
}

impl Restored {
    fn nothing(summary: String) -> Self {
        Self {
            level: LogLevel::Info,
            state: None,
            summary,
            warnings: Vec::new(),
        }
    }

    /// Logs the summary and every warning.
    pub fn log(&self, node: &Node) {
        rosout!(*node, self.level, "{}", self.summary);
        for warning in &self.warnings {
            rosout!(*node, LogLevel::Warn, "{warning}");
        }
    }
}

/// `<state_dir or log_dir>/<namespace>.<node>.state`: one file per node of the graph, so nodes
/// sharing a folder keep apart.
pub(crate) fn state_path(setup: &NodeSetup) -> PathBuf {
    let params = &setup.params;
    let dir = match params.node.state_dir.is_empty() {
        true => &params.node.log_dir,
        false => &params.node.state_dir,
    };
    let namespace = setup.namespace.trim_matches('/').replace('/', ".");
    let stem = match namespace.is_empty() {
        true => setup.node_name.clone(),
        false => format!("{namespace}.{}", setup.node_name),
    };
    Path::new(dir).join(format!("{stem}.state"))
}

/// Reads the state at `path` for the node `setup` names and decides whether to restore it;
/// its parameters set at run time are applied to `setup` here, before the node declares them.
/// An unreadable file is moved aside (and named), so that a bad file never stops a start.
pub fn restore(setup: &mut NodeSetup, path: &Path, now_ns: u64) -> Restored {
    let shown = path.display();
    if !setup.params.node.state_enabled {
        return Restored::nothing("no world state kept (state_enabled is false)".to_owned());
    }
    if !setup.params.node.state_restore {
        return Restored::nothing(format!(
            "world state not restored (state_restore is false); {shown} is rewritten from now on"
        ));
    }
    let state = match WorldState::read(path) {
        Ok(Some(state)) => state,
        Ok(None) => {
            return Restored::nothing(format!("no world state at {shown}: starting empty"));
        }
        Err(e) => {
            let aside = match world_state::move_aside(path, now_ns) {
                Ok(aside) => format!("moved aside to {}", aside.display()),
                Err(move_error) => format!("cannot move it aside: {move_error}"),
            };
            return Restored {
                level: LogLevel::Warn,
                ..Restored::nothing(format!(
                    "world state not restored, starting empty: unreadable ({e}); {aside}"
                ))
            };
        }
    };
    let age_s = state.age_s(now_ns);
    if age_s > setup.params.node.state_max_age_s {
        return Restored::nothing(format!(
            "world state at {shown} not restored: written {age_s:.0} s ago, more than \
             state_max_age_s = {} s; starting empty",
            setup.params.node.state_max_age_s
        ));
    }
    let qualified_name = setup.qualified_name();
    if state.node != qualified_name {
        return Restored::nothing(format!(
            "world state at {shown} not restored: it is {}'s, not {qualified_name}'s",
            state.node
        ));
    }
    let mut warnings = Vec::new();
    let mut runtime_params = BTreeMap::new();
    for (name, value) in &state.runtime_params {
        match setup.params.with_value(name, value.clone()) {
            Ok(params) if params.node.fleet == setup.params.node.fleet => {
                setup.params = params;
                runtime_params.insert(name.clone(), value.clone());
            }
            Ok(_) => warnings.push(format!("restored parameter {name} ignored: fleet is fixed")),
            Err(e) => warnings.push(format!("restored parameter {name} ignored: {e}")),
        }
    }
    let states = state
        .uavs
        .iter()
        .filter(|uav| uav.mission.latest.is_some())
        .count();
    let summary = format!(
        "restored the world state of {shown}, written {age_s:.3} s ago (Unix time {:.3} s): \
         {} clusters, {states} UAV states, {} parameters set at run time, plan_seq {}",
        state.written_unix_ns as f64 * 1e-9,
        state.clusters.len(),
        runtime_params.len(),
        state.plan_seq
    );
    Restored {
        level: LogLevel::Info,
        state: Some(WorldState {
            runtime_params,
            ..state
        }),
        summary,
        warnings,
    }
}

/// Where the state is written (nowhere when `state_enabled` is false), and whether writing
/// fails (logged once when it starts failing and once when it works again, as the recorder's
/// faults are). When to write is the session's decision.
pub struct Durable {
    pub path: PathBuf,
    pub enabled: bool,
    pub failing: bool,
    pub writes: u64,
}

impl Durable {
    pub fn new(path: PathBuf, enabled: bool) -> Self {
        Self {
            path,
            enabled,
            failing: false,
            writes: 0,
        }
    }

    /// Writes `state`; whether it worked. A failure is logged, not fatal: planning goes on,
    /// and the next write tries again.
    pub fn write(&mut self, node: &Node, state: &WorldState) -> bool {
        if self.writes == 0 || self.failing {
            if let Some(folder) = self.path.parent().filter(|f| !f.as_os_str().is_empty()) {
                // A failure here shows as the write's own error below.
                let _ = std::fs::create_dir_all(folder);
            }
        }
        match (state.write(&self.path), self.failing) {
            (Ok(()), failing) => {
                self.writes += 1;
                self.failing = false;
                if failing {
                    rosout!(*node, LogLevel::Info, "the world state is written again");
                }
                true
            }
            (Err(e), false) => {
                self.failing = true;
                rosout!(
                    *node,
                    LogLevel::Error,
                    "{e}; planning goes on, but a restart would lose what was accepted since"
                );
                false
            }
            (Err(_), true) => false,
        }
    }
}
