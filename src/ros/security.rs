//! SROS2 for every participant the process makes, with rcl's semantics:
//!
//! - `ROS_SECURITY_ENABLE=true` (exactly) turns security on; anything else leaves it off.
//! - `ROS_SECURITY_STRATEGY=Enforce` (exactly) refuses to run without valid credentials;
//!   anything else is `Permissive`: a missing keystore, enclave or enclave file is a warning and
//!   the participant runs unsecured. Files that are there but invalid (a tampered signature, an
//!   expired certificate) are an error under either strategy, as with rmw_fastrtps.
//! - The enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE` if set, else the process's `--enclave`
//!   (`--ros-args --enclave` for the node), else `/`; its files are in
//!   `$ROS_SECURITY_KEYSTORE/enclaves/<enclave>`.

use std::path::{Path, PathBuf};

/// The files of an enclave folder, as sros2 writes them and rmw reads them.
const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// The enclave a process uses when neither `--enclave` nor the override names one.
const DEFAULT_ENCLAVE: &str = "/";

/// What to do when the credentials are not there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Strategy {
    Enforce,
    Permissive,
}

/// The `ROS_SECURITY_*` variables (`None`: unset).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SecurityEnv {
    pub enable: Option<String>,
    pub strategy: Option<String>,
    pub keystore: Option<String>,
    pub enclave_override: Option<String>,
}

impl SecurityEnv {
    /// This process's variables.
    pub fn from_process() -> Self {
        let var = |name| std::env::var(name).ok();
        Self {
            enable: var("ROS_SECURITY_ENABLE"),
            strategy: var("ROS_SECURITY_STRATEGY"),
            keystore: var("ROS_SECURITY_KEYSTORE"),
            enclave_override: var("ROS_SECURITY_ENCLAVE_OVERRIDE"),
        }
    }
}

/// How a participant of this process is secured.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Security {
    /// `ROS_SECURITY_ENABLE` is not `true`.
    Off,
    /// DDS Security with the credentials in `dir` (every file of `ENCLAVE_FILES` is there).
    Enclave { enclave: String, dir: PathBuf },
    /// Permissive, and the credentials are not there: unsecured, with this warning.
    PermissiveWithout { warning: String },
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SecurityError {
    #[error(
        "enclave {0:?}: expected an absolute name such as /uav/uav_aoi_planner (from \
         ROS_SECURITY_ENCLAVE_OVERRIDE or --enclave)"
    )]
    EnclaveName(String),
    #[error("ROS_SECURITY_ENABLE=true, but ROS_SECURITY_KEYSTORE is not set")]
    NoKeystore,
    #[error("enclave {enclave}: no folder {dir}")]
    NoEnclave { enclave: String, dir: PathBuf },
    #[error("enclave {enclave}: cannot read {path}")]
    MissingFile {
        enclave: String,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The files are there, but DDS Security refused them (a bad signature, an expired
    /// certificate, a subject without a grant); `reason` is the DDS stack's, naming the file.
    #[error("enclave {enclave} ({dir}): the credentials were refused: {reason}")]
    Refused {
        enclave: String,
        dir: PathBuf,
        reason: String,
    },
}

impl Security {
    /// This process's security, with `enclave` the one its arguments name (`None`: `/`).
    pub fn from_process(enclave: Option<&str>) -> Result<Self, SecurityError> {
        Self::resolve(&SecurityEnv::from_process(), enclave)
    }

    /// The security `env` gives a process whose arguments name `enclave`.
    pub fn resolve(env: &SecurityEnv, enclave: Option<&str>) -> Result<Self, SecurityError> {
        if env.enable.as_deref() != Some("true") {
            return Ok(Self::Off);
        }
        let strategy = match env.strategy.as_deref() {
            Some("Enforce") => Strategy::Enforce,
            _ => Strategy::Permissive,
        };
        let enclave = match env.enclave_override.as_deref() {
            Some(name) if !name.is_empty() => name,
            _ => enclave.unwrap_or(DEFAULT_ENCLAVE),
        };
        check_enclave_name(enclave)?;
        let missing = |error: SecurityError| match strategy {
            Strategy::Enforce => Err(error),
            Strategy::Permissive => Ok(Self::PermissiveWithout {
                warning: format!(
                    "{error}; ROS_SECURITY_STRATEGY is not Enforce, so running WITHOUT security"
                ),
            }),
        };
        let keystore = match env.keystore.as_deref() {
            Some(keystore) if !keystore.is_empty() => keystore,
            _ => return missing(SecurityError::NoKeystore),
        };
        let dir = enclave_dir(Path::new(keystore), enclave);
        if !dir.is_dir() {
            return missing(SecurityError::NoEnclave {
                enclave: enclave.to_owned(),
                dir,
            });
        }
        for file in ENCLAVE_FILES {
            let path = dir.join(file);
            if let Err(source) = std::fs::File::open(&path) {
                return missing(SecurityError::MissingFile {
                    enclave: enclave.to_owned(),
                    path,
                    source,
                });
            }
        }
        Ok(Self::Enclave {
            enclave: enclave.to_owned(),
            dir,
        })
    }

    /// What to tell the user when the participant runs unsecured against a request for security.
    pub fn warning(&self) -> Option<&str> {
        match self {
            Self::PermissiveWithout { warning } => Some(warning),
            _ => None,
        }
    }
}

/// `<keystore>/enclaves/<enclave>`, as rcl resolves it (`/` is the `enclaves` folder itself).
fn enclave_dir(keystore: &Path, enclave: &str) -> PathBuf {
    enclave
        .split('/')
        .filter(|part| !part.is_empty())
        .fold(keystore.join("enclaves"), |dir, part| dir.join(part))
}

/// An enclave is a fully qualified name: `/`, or `/`-separated ROS name tokens.
fn check_enclave_name(enclave: &str) -> Result<(), SecurityError> {
    let token = |part: &str| {
        !part.is_empty()
            && !part.starts_with(|c: char| c.is_ascii_digit())
            && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    let valid = enclave == DEFAULT_ENCLAVE
        || enclave
            .strip_prefix('/')
            .is_some_and(|rest| rest.split('/').all(token));
    match valid {
        true => Ok(()),
        false => Err(SecurityError::EnclaveName(enclave.to_owned())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(strategy: &str, keystore: &Path, enclave_override: Option<&str>) -> SecurityEnv {
        SecurityEnv {
            enable: Some("true".into()),
            strategy: Some(strategy.into()),
            keystore: Some(keystore.display().to_string()),
            enclave_override: enclave_override.map(str::to_owned),
        }
    }

    /// A keystore with one complete enclave `/uav/planner` and one without its permissions.
    fn keystore() -> tempfile::TempDir {
        let keystore = tempfile::tempdir().unwrap();
        for (enclave, files) in [
            ("uav/planner", &ENCLAVE_FILES[..]),
            ("uav/partial", &ENCLAVE_FILES[..5]),
        ] {
            let dir = keystore.path().join("enclaves").join(enclave);
            std::fs::create_dir_all(&dir).unwrap();
            for file in files {
                std::fs::write(dir.join(file), "x").unwrap();
            }
        }
        keystore
    }

    #[test]
    fn off_unless_enable_is_exactly_true() {
        for enable in [None, Some("false"), Some("TRUE"), Some("1"), Some("")] {
            let env = SecurityEnv {
                enable: enable.map(str::to_owned),
                strategy: Some("Enforce".into()),
                ..SecurityEnv::default()
            };
            assert_eq!(
                Security::resolve(&env, Some("/x")).unwrap(),
                Security::Off,
                "{enable:?}"
            );
        }
    }

    #[test]
    fn the_override_wins_over_the_argument_and_the_argument_over_the_root() {
        let keystore = keystore();
        let dir = keystore.path().join("enclaves/uav/planner");
        let secured = |env: &SecurityEnv, arg| match Security::resolve(env, arg).unwrap() {
            Security::Enclave { dir, .. } => dir,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            secured(&env("Enforce", keystore.path(), None), Some("/uav/planner")),
            dir
        );
        assert_eq!(
            secured(
                &env("Enforce", keystore.path(), Some("/uav/planner")),
                Some("/other")
            ),
            dir
        );
        // No argument: the root enclave, `enclaves/` itself, which has no credentials here.
        let error = Security::resolve(&env("Enforce", keystore.path(), None), None).unwrap_err();
        assert!(
            matches!(error, SecurityError::MissingFile { ref enclave, ref path, .. }
                if enclave == "/" && path == &keystore.path().join("enclaves/identity_ca.cert.pem")),
            "{error}"
        );
    }

    #[test]
    fn enforce_names_what_is_missing_and_permissive_runs_unsecured_with_a_warning() {
        let keystore = keystore();
        let cases = [
            (Some("/uav/absent"), "no folder"),
            (Some("/uav/partial"), "permissions.p7s"),
        ];
        for (enclave, named) in cases {
            let error =
                Security::resolve(&env("Enforce", keystore.path(), None), enclave).unwrap_err();
            assert!(error.to_string().contains(named), "{error}");
            let permissive =
                Security::resolve(&env("Permissive", keystore.path(), None), enclave).unwrap();
            let warning = permissive.warning().expect("a warning");
            assert!(
                warning.contains(named) && warning.contains("WITHOUT security"),
                "{warning}"
            );
        }
        let no_keystore = SecurityEnv {
            keystore: None,
            ..env("Enforce", keystore.path(), None)
        };
        assert!(matches!(
            Security::resolve(&no_keystore, Some("/uav/planner")),
            Err(SecurityError::NoKeystore)
        ));
        // Any strategy but `Enforce` is permissive, as in rcl.
        let other = env("enforce", keystore.path(), None);
        assert!(Security::resolve(&other, Some("/uav/absent"))
            .unwrap()
            .warning()
            .is_some());
    }

    #[test]
    fn enclave_names_are_absolute_ros_names() {
        let keystore = keystore();
        for bad in [
            "uav/planner",
            "/uav/../x",
            "/uav//planner",
            "/uav/plan-ner",
            "/1uav",
            "/uav/",
        ] {
            let error = Security::resolve(&env("Permissive", keystore.path(), None), Some(bad))
                .unwrap_err();
            assert!(
                matches!(error, SecurityError::EnclaveName(ref name) if name == bad),
                "{bad}: {error}"
            );
        }
        assert_eq!(enclave_dir(Path::new("/k"), "/"), Path::new("/k/enclaves"));
        assert_eq!(
            enclave_dir(Path::new("/k"), "/a/b"),
            Path::new("/k/enclaves/a/b")
        );
    }
}
