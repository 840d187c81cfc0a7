//! `replay` and `recover`: checking and rescuing the node's MCAP recordings.

use std::path::PathBuf;
use std::process::ExitCode;

use uav_aoi_planner::logging::{recover as recovery, replay as replaying};

use crate::common::emit;

/// Exit status of `replay` when a plan differs from its replay (or there was none to replay).
const EXIT_REPLAY_MISMATCH: u8 = 4;

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// An `.mcap` file of a recording folder.
    file: PathBuf,
}

#[derive(clap::Args)]
pub struct RecoverArgs {
    input: PathBuf,
    output: PathBuf,
}

pub fn replay(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let report = replaying::replay(&args.file)?;
    let mut text: String = report
        .differences
        .iter()
        .map(|d| format!("{d}\n"))
        .collect();
    text.push_str(&format!(
        "{}: {} plans replayed, {} differ\n",
        args.file.display(),
        report.plans_checked,
        report.differences.len()
    ));
    emit(&text)?;
    Ok(
        if report.differences.is_empty() && report.plans_checked > 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(EXIT_REPLAY_MISMATCH)
        },
    )
}

pub fn recover(args: RecoverArgs) -> anyhow::Result<ExitCode> {
    let recovered = recovery::recover(&args.input, &args.output)?;
    emit(&format!(
        "{}: {} messages and {} metadata records recovered{}\n",
        args.output.display(),
        recovered.messages,
        recovered.metadata_records,
        match &recovered.cut_short_by {
            Some(reason) => format!("; the input was cut short ({reason})"),
            None => "; the input was complete".to_owned(),
        }
    ))?;
    Ok(ExitCode::SUCCESS)
}
