//! `replay` and `recover`: checking and rescuing the node's MCAP recordings.

use std::path::PathBuf;
use std::process::ExitCode;

use uav_aoi_planner::logging::{recover as recovery, replay as replaying};

use crate::common::emit;
#[cfg(feature = "plots")]
use crate::plan::{draw_fleet, draw_single};
#[cfg(feature = "plots")]
use anyhow::Context;

/// Exit status of `replay` when a plan differs from its replay (or there was none to replay).
const EXIT_REPLAY_MISMATCH: u8 = 4;

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// An `.mcap` file of a recording folder.
    file: PathBuf,
    /// Also draw every replayed plan as a map, `DIR/plan_<plan_seq>.svg`.
    #[cfg(feature = "plots")]
    #[arg(long, value_name = "DIR")]
    svg: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct RecoverArgs {
    input: PathBuf,
    output: PathBuf,
}

pub fn replay(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    #[cfg(feature = "plots")]
    let report = match &args.svg {
        Some(dir) => replay_drawing(&args.file, dir)?,
        None => replaying::replay(&args.file)?,
    };
    #[cfg(not(feature = "plots"))]
    let report = replaying::replay(&args.file)?;
    let mut text: String = report
        .differences
        .iter()
        .map(|d| format!("{d}\n"))
        .collect();
    let px4 = match report.px4_orders_checked {
        0 => String::new(),
        orders => format!(", {orders} PX4 orders"),
    };
    text.push_str(&format!(
        "{}: {} plans, {} session turns{px4} replayed, {} differ\n",
        args.file.display(),
        report.plans_checked,
        report.turns_checked,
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

/// `replay`, drawing the map of every replayed plan into `dir`; the first drawing error ends
/// the drawing (and is returned after the replay), not the replay.
#[cfg(feature = "plots")]
fn replay_drawing(
    file: &std::path::Path,
    dir: &std::path::Path,
) -> anyhow::Result<replaying::ReplayReport> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let mut drawing_error = None;
    let report = replaying::replay_each(file, |replayed| {
        if drawing_error.is_some() {
            return;
        }
        let svg = dir.join(format!("plan_{:05}.svg", replayed.plan_seq));
        let title = format!("plan {}: ", replayed.plan_seq);
        let (instance, params) = (&replayed.input.instance, &replayed.input.params);
        let planned = replayed.outcome;
        let drawn = match (&instance.uavs, &planned.plans[..]) {
            (None, [single]) => draw_single(Some(&svg), instance, &single.plan, params, &title),
            _ => draw_fleet(Some(&svg), instance, planned, params, &title),
        };
        if let Err(e) = drawn {
            drawing_error = Some(e);
        }
    })?;
    match drawing_error {
        Some(e) => Err(e),
        None => Ok(report),
    }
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
