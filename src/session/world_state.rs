//! The node's durable world state: everything it has accepted that a plan depends on (the
//! clusters, each UAV's newest state, the fleet's lost UAVs and how long each has been silent,
//! the last `plan_seq`, the parameters set at run time), so that a restarted node goes on where
//! it stopped (`docs/NODE.md`, *Restarts*).
//!
//! One file, replaced whole (`atomic_file::write`: a temporary file, fsync, rename), so a crash
//! at any instant leaves the previous or the new version. Its first line names the format and
//! carries the length and CRC-32 of the JSON body that follows, so a truncated or damaged file
//! is recognised as such rather than half-read.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::atomic_file;
use crate::instance::Cluster;
use crate::interfaces::mission::MissionSnapshot;

/// The first word of every state file, then the format version.
const MAGIC: &str = "uav_aoi_planner-world-state";
const FORMAT_VERSION: u32 = 1;

/// What one UAV's part of the state holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavSnapshot {
    /// Its fleet name; empty for the node's own UAV.
    pub name: String,
    pub mission: MissionSnapshot,
    /// How long before the write its last state had been accepted (s): a fleet's state
    /// timeout goes on from there.
    pub silent_for_s: Option<f64>,
    /// Fleet mode: left out of plans, its state having stopped arriving.
    pub lost: bool,
}

/// The node's world state at one instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldState {
    /// The node, `<namespace>/<name>`, whose state this is.
    pub node: String,
    /// When it was written (Unix time, ns).
    pub written_unix_ns: u64,
    /// The `plan_seq` of the last plan published.
    pub plan_seq: u32,
    pub clusters: Vec<Cluster>,
    /// One per UAV of the node, in the node's order.
    pub uavs: Vec<UavSnapshot>,
    /// Parameters set at run time (`set_parameters`), by name.
    pub runtime_params: BTreeMap<String, serde_json::Value>,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorldStateError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a world state file of format {FORMAT_VERSION}: {reason}")]
    Header { path: PathBuf, reason: String },
    #[error(
        "{path}: damaged: the header promises {expected_bytes} bytes with CRC-32 \
         {expected_crc:08x}, the file holds {found_bytes} bytes with CRC-32 {found_crc:08x}"
    )]
    Damaged {
        path: PathBuf,
        expected_bytes: usize,
        expected_crc: u32,
        found_bytes: usize,
        found_crc: u32,
    },
    #[error("{path}: {source}")]
    Json {
        path: PathBuf,
        source: serde_path_to_error::Error<serde_json::Error>,
    },
}

impl WorldState {
    /// The file's bytes: the header line, then the JSON body.
    fn to_bytes(&self) -> Vec<u8> {
        let body = serde_json::to_vec(self).expect("a world state always serialises");
        let mut bytes = format!(
            "{MAGIC} {FORMAT_VERSION} {} {:08x}\n",
            body.len(),
            crc32fast::hash(&body)
        )
        .into_bytes();
        bytes.extend_from_slice(&body);
        bytes
    }

    /// Parses a file's bytes; `path` only names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, WorldStateError> {
        let header_error = |reason: &str| WorldStateError::Header {
            path: path.to_owned(),
            reason: reason.to_owned(),
        };
        let newline = bytes
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| header_error("no header line"))?;
        let header = std::str::from_utf8(&bytes[..newline])
            .map_err(|_| header_error("the header line is not text"))?;
        let fields: Vec<&str> = header.split(' ').collect();
        if fields[0] != MAGIC {
            return Err(header_error(&format!("it starts with {:?}", fields[0])));
        }
        let [_, version, length, crc] = fields[..] else {
            return Err(header_error("the header line has not four fields"));
        };
        if version != FORMAT_VERSION.to_string() {
            return Err(header_error(&format!("it is of format {version:?}")));
        }
        let expected_bytes: usize = length
            .parse()
            .map_err(|_| header_error("the length is not a number"))?;
        let expected_crc = u32::from_str_radix(crc, 16)
            .map_err(|_| header_error("the CRC-32 is not hexadecimal"))?;
        let body = &bytes[newline + 1..];
        let found_crc = crc32fast::hash(body);
        if body.len() != expected_bytes || found_crc != expected_crc {
            return Err(WorldStateError::Damaged {
                path: path.to_owned(),
                expected_bytes,
                expected_crc,
                found_bytes: body.len(),
                found_crc,
            });
        }
        let mut json = serde_json::Deserializer::from_slice(body);
        serde_path_to_error::deserialize(&mut json).map_err(|source| WorldStateError::Json {
            path: path.to_owned(),
            source,
        })
    }

    /// Replaces the file at `path` by this state.
    pub fn write(&self, path: &Path) -> Result<(), WorldStateError> {
        atomic_file::write(path, &self.to_bytes()).map_err(|source| WorldStateError::Write {
            path: path.to_owned(),
            source,
        })
    }

    /// The state at `path`; `None` when there is no file.
    pub fn read(path: &Path) -> Result<Option<Self>, WorldStateError> {
        match std::fs::read(path) {
            Ok(bytes) => Self::from_bytes(&bytes, path).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(WorldStateError::Read {
                path: path.to_owned(),
                source,
            }),
        }
    }

    /// How old the state is at `now_unix_ns` (s; 0 for a state from the future, whose clock
    /// was ahead).
    pub(crate) fn age_s(&self, now_unix_ns: u64) -> f64 {
        now_unix_ns.saturating_sub(self.written_unix_ns) as f64 * 1e-9
    }
}

/// Moves a state file that cannot be read out of the way, to `<path>.corrupt-<unix ns>`
/// beside it, so that the node starts empty and the file stays for a post-mortem; where it
/// went.
pub(crate) fn move_aside(path: &Path, now_unix_ns: u64) -> std::io::Result<PathBuf> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".corrupt-{now_unix_ns}"));
    let aside = path.with_file_name(name);
    std::fs::rename(path, &aside)?;
    Ok(aside)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::UavState;
    use crate::interfaces::messages::{StateRef, Time};
    use crate::interfaces::mission::Accepted;

    fn state() -> WorldState {
        WorldState {
            node: "/uav/uav_aoi_planner".into(),
            written_unix_ns: 1_700_000_000_000_000_000,
            plan_seq: 41,
            clusters: vec![Cluster {
                id: 7,
                x: 120.5,
                y: -3.25,
                node_count: 12,
            }],
            uavs: vec![UavSnapshot {
                name: String::new(),
                mission: MissionSnapshot {
                    latest: Some(Accepted {
                        reference: StateRef {
                            seq: 5,
                            stamp: Time {
                                sec: 10,
                                nanosec: 7,
                            },
                        },
                        state: UavState {
                            x: 1.0,
                            y: 2.0,
                            packets_on_board: 30,
                            age_on_board_s: 12.5,
                            oldest_age_on_board_s: 3.0,
                            energy_budget_j: Some(4.5e5),
                        },
                        collected: [3, 4].into(),
                    }),
                    accepted: 5,
                    energy_remaining_j: Some(2.5e5),
                },
                silent_for_s: Some(0.25),
                lost: false,
            }],
            runtime_params: [("strategy".to_owned(), serde_json::json!("ls"))].into(),
        }
    }

    #[test]
    fn a_written_state_reads_back_equal() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("node.state");
        assert!(WorldState::read(&path).unwrap().is_none());
        state().write(&path).unwrap();
        assert_eq!(WorldState::read(&path).unwrap(), Some(state()));
        let newer = WorldState {
            plan_seq: 42,
            ..state()
        };
        newer.write(&path).unwrap();
        assert_eq!(WorldState::read(&path).unwrap().unwrap().plan_seq, 42);
    }

    #[test]
    fn truncated_damaged_and_garbage_files_are_errors_that_name_the_file() {
        let path = Path::new("/somewhere/node.state");
        let bytes = state().to_bytes();
        let truncated = &bytes[..bytes.len() - 10];
        let mut flipped = bytes.clone();
        let last = flipped.len() - 3;
        flipped[last] ^= 0x01;
        let cases: [(&[u8], &str); 5] = [
            (truncated, "damaged"),
            (&flipped, "damaged"),
            (b"\x00\xff garbage \x13", "no header line"),
            (b"{\"node\": 1}\n{}", "starts with"),
            (b"uav_aoi_planner-world-state 2 2 0\n{}", "format \"2\""),
        ];
        for (bytes, expected) in cases {
            let err = WorldState::from_bytes(bytes, path).unwrap_err().to_string();
            assert!(err.starts_with("/somewhere/node.state: "), "{err}");
            assert!(err.contains(expected), "{err}");
        }
        // Each prefix of a valid file (what a torn write would leave) is refused.
        for cut in 0..bytes.len() {
            assert!(
                WorldState::from_bytes(&bytes[..cut], path).is_err(),
                "{cut}"
            );
        }
    }

    #[test]
    fn a_body_of_the_wrong_shape_names_the_field() {
        let body = br#"{"node":"/n","written_unix_ns":1,"plan_seq":"x","clusters":[],"uavs":[],"runtime_params":{}}"#;
        let mut bytes =
            format!("{MAGIC} 1 {} {:08x}\n", body.len(), crc32fast::hash(body)).into_bytes();
        bytes.extend_from_slice(body);
        let err = WorldState::from_bytes(&bytes, Path::new("s"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("plan_seq"), "{err}");
    }

    #[test]
    fn an_unreadable_file_is_moved_aside() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("node.state");
        std::fs::write(&path, b"garbage").unwrap();
        let aside = move_aside(&path, 99).unwrap();
        assert_eq!(aside, dir.path().join("node.state.corrupt-99"));
        assert!(!path.exists() && aside.exists());
        assert!(WorldState::read(&path).unwrap().is_none());
    }

    #[test]
    fn age_is_never_negative() {
        let state = state();
        assert_eq!(state.age_s(state.written_unix_ns - 5), 0.0);
        assert!((state.age_s(state.written_unix_ns + 2_500_000_000) - 2.5).abs() < 1e-9);
    }
}
