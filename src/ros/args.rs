//! The ROS 2 command-line arguments the node understands (ros2-client does not parse them):
//! `--ros-args` followed by `-r __ns:=NS`, `-r __node:=NAME`, `--params-file FILE` and
//! `-p NAME:=VALUE` (long forms `--remap` and `--param` too) and `-e ENCLAVE` (`--enclave`),
//! up to an optional `--`.

use std::path::PathBuf;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    pub namespace: Option<String>,
    pub node_name: Option<String>,
    pub params_files: Vec<PathBuf>,
    /// `-p NAME:=VALUE` in the order given; VALUE is YAML (`20.0`, `true`, `"ls"`).
    pub overrides: Vec<(String, String)>,
    /// `--enclave`: the SROS2 enclave (`ROS_SECURITY_ENCLAVE_OVERRIDE` wins over it).
    pub enclave: Option<String>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RosArgsError {
    #[error("ROS argument `{0}` needs a value")]
    MissingValue(String),
    #[error("ROS argument `{flag} {value}`: expected NAME:=VALUE")]
    NotAnAssignment { flag: String, value: String },
    #[error("remapping `{0}`: only `__ns:=` and `__node:=` are supported")]
    UnsupportedRemap(String),
    #[error(
        "unknown ROS argument `{0}` (supported: -r/--remap, -p/--param, --params-file, \
         -e/--enclave)"
    )]
    Unknown(String),
    #[error("namespace `{0}` must start with `/`")]
    RelativeNamespace(String),
    #[error("unexpected argument `{0}` before --ros-args")]
    Unexpected(String),
}

impl RosArgs {
    /// Parses the arguments after the `node` subcommand.
    pub fn parse<S: AsRef<str>>(args: &[S]) -> Result<Self, RosArgsError> {
        let mut parsed = RosArgs::default();
        let mut in_ros_args = false;
        let mut args = args.iter().map(AsRef::as_ref);
        while let Some(arg) = args.next() {
            if arg == "--ros-args" {
                in_ros_args = true;
                continue;
            }
            if !in_ros_args {
                return Err(RosArgsError::Unexpected(arg.to_owned()));
            }
            let mut value_of = |flag: &str| {
                args.next()
                    .map(str::to_owned)
                    .ok_or_else(|| RosArgsError::MissingValue(flag.to_owned()))
            };
            match arg {
                "--" => in_ros_args = false,
                "-r" | "--remap" => {
                    let value = value_of(arg)?;
                    let (name, target) = split_assignment(arg, &value)?;
                    match name {
                        "__ns" => {
                            if !target.starts_with('/') {
                                return Err(RosArgsError::RelativeNamespace(target.to_owned()));
                            }
                            parsed.namespace = Some(target.to_owned());
                        }
                        "__node" | "__name" => parsed.node_name = Some(target.to_owned()),
                        _ => return Err(RosArgsError::UnsupportedRemap(value.clone())),
                    }
                }
                "-p" | "--param" => {
                    let value = value_of(arg)?;
                    let (name, yaml) = split_assignment(arg, &value)?;
                    parsed.overrides.push((name.to_owned(), yaml.to_owned()));
                }
                "--params-file" => parsed.params_files.push(PathBuf::from(value_of(arg)?)),
                "-e" | "--enclave" => parsed.enclave = Some(value_of(arg)?),
                other => return Err(RosArgsError::Unknown(other.to_owned())),
            }
        }
        Ok(parsed)
    }
}

fn split_assignment<'a>(flag: &str, value: &'a str) -> Result<(&'a str, &'a str), RosArgsError> {
    value
        .split_once(":=")
        .filter(|(name, _)| !name.is_empty())
        .ok_or_else(|| RosArgsError::NotAnAssignment {
            flag: flag.to_owned(),
            value: value.to_owned(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_supported_arguments() {
        let args = RosArgs::parse(&[
            "--ros-args",
            "-r",
            "__ns:=/uav3",
            "--remap",
            "__node:=planner_3",
            "--params-file",
            "config/uav_aoi_planner.yaml",
            "-p",
            "speed_mps:=20.0",
            "--param",
            "strategy:=exact",
            "--enclave",
            "/uav3/planner_3",
        ])
        .unwrap();
        assert_eq!(args.namespace.as_deref(), Some("/uav3"));
        assert_eq!(args.node_name.as_deref(), Some("planner_3"));
        assert_eq!(
            args.params_files,
            vec![PathBuf::from("config/uav_aoi_planner.yaml")]
        );
        assert_eq!(
            args.overrides,
            vec![
                ("speed_mps".to_owned(), "20.0".to_owned()),
                ("strategy".to_owned(), "exact".to_owned())
            ]
        );
        assert_eq!(args.enclave.as_deref(), Some("/uav3/planner_3"));
        assert_eq!(RosArgs::parse::<&str>(&[]).unwrap(), RosArgs::default());
    }

    #[test]
    fn rejects_what_it_cannot_honour() {
        let cases: [&[&str]; 7] = [
            &["--ros-args", "-r"],
            &["--ros-args", "--enclave"],
            &["--ros-args", "-p", "speed_mps=20"],
            &["--ros-args", "-r", "plan:=other_plan"],
            &["--ros-args", "--log-level", "debug"],
            &["--ros-args", "-r", "__ns:=uav3"],
            &["speed"],
        ];
        for args in cases {
            assert!(RosArgs::parse(args).is_err(), "{args:?}");
        }
    }
}
