//! What several commands share: parameter files, model options, output.

use std::path::{Path, PathBuf};

use anyhow::Context;
use uav_aoi_planner::geo::{Datum, Geodesy};
use uav_aoi_planner::params::PolicyDevice;
use uav_aoi_planner::Params;

#[derive(clap::Args)]
pub struct ModelArgs {
    /// A trained transformer folder (policy.json + policy.bpk) for every size; default: the shipped
    /// models (one up to 23 clusters, one for 24-60, one for larger instances, decoding locally
    /// for sampling and sampling-ls; reconstruct has its own).
    #[arg(long)]
    model: Option<PathBuf>,
    /// A trained pointer network folder for ptr-greedy / ptr-sampling; default: the shipped one.
    #[arg(long)]
    pointer_model: Option<PathBuf>,
    /// Where the networks run: cpu, or gpu in builds with --features gpu.
    #[arg(long, value_parser = parse_device)]
    device: Option<PolicyDevice>,
}

impl ModelArgs {
    pub fn apply(self, params: &mut Params) {
        if let Some(model) = self.model {
            params.planner.model_path = model.display().to_string();
        }
        if let Some(model) = self.pointer_model {
            params.planner.pointer_model_path = model.display().to_string();
        }
        if let Some(device) = self.device {
            params.planner.policy_device = device;
        }
    }
}

/// `cpu` or `gpu`, as the parameter `policy_device` spells them.
pub fn parse_device(name: &str) -> Result<PolicyDevice, String> {
    parse_named(name, "`cpu` or `gpu`")
}

/// A value spelled as in the library's files (its serde name), so the names live in one place.
pub fn parse_named<T: serde::de::DeserializeOwned>(
    name: &str,
    expected: &str,
) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|_| format!("{name:?}: expected {expected}"))
}

/// The parameter file's values, or the built-in defaults without one.
pub fn load_params(path: Option<&Path>) -> anyhow::Result<Params> {
    Ok(match path {
        Some(path) => Params::from_yaml_file(path)?,
        None => Params::default(),
    })
}

/// Writes to stdout; a reader that went away (`| head`) is not an error.
pub fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// `text` and a newline to `path`, or to stdout without one.
pub fn write_output(path: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match path {
        Some(path) => std::fs::write(path, format!("{text}\n"))
            .with_context(|| format!("{}: cannot write", path.display())),
        None => emit(&format!("{text}\n")),
    }
}

/// A duration argument given in seconds: finite, >= 0, at most a year.
#[cfg(any(feature = "learned", feature = "ros"))]
pub fn duration_arg(flag: &str, seconds: f64) -> anyhow::Result<std::time::Duration> {
    const YEAR_S: f64 = 365.25 * 86_400.0;
    (0.0..=YEAR_S)
        .contains(&seconds)
        .then(|| std::time::Duration::try_from_secs_f64(seconds).ok())
        .flatten()
        .with_context(|| format!("{flag}: {seconds} s must lie in [0, one year]"))
}

/// Where the map frame lies on the Earth, as `plan` and `export` take it.
#[derive(clap::Args)]
pub struct DatumArgs {
    /// The map frame's origin on the ground: latitude and longitude (degrees, WGS-84) and
    /// altitude above mean sea level (m). Places positions given as latitude/longitude and
    /// adds them to the plan; must equal the file's datum when it has one.
    #[arg(long, value_name = "LAT,LON,ALT", allow_hyphen_values = true)]
    datum: Option<String>,
    /// The map frame's projection: wgs84-enu (the WGS-84 tangent plane, default) or px4-aeqd
    /// (PX4's local frame).
    #[arg(long, value_parser = parse_geodesy, requires = "datum")]
    geodesy: Option<Geodesy>,
}

impl DatumArgs {
    pub fn datum(&self) -> anyhow::Result<Option<Datum>> {
        self.datum
            .as_deref()
            .map(|text| Datum::parse(text, self.geodesy.unwrap_or_default()))
            .transpose()
            .context("--datum")
    }
}

pub fn parse_geodesy(name: &str) -> Result<Geodesy, String> {
    parse_named(name, "`wgs84-enu` or `px4-aeqd`")
}
