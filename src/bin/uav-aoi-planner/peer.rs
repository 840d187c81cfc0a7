//! `candidates` and `score`: what an outside solver needs to plan an instance as this project
//! models it (every cluster's candidate hover points with their hover times), and this
//! project's own evaluation of the tour it returns, so that peers are compared on one objective.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use serde::{Deserialize, Serialize};
use uav_aoi_planner::evaluation::{evaluate, Visit};
use uav_aoi_planner::instance::Instance;
use uav_aoi_planner::model::Problem;

use crate::common::{load_params, write_output};

#[derive(clap::Args)]
pub struct CandidatesArgs {
    #[arg(long)]
    instance: PathBuf,
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// Output file (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct ScoreArgs {
    #[arg(long)]
    instance: PathBuf,
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// A tour as JSON: `{"points": [p, ...]}`, global candidate indices as `candidates` numbers
    /// them, in visiting order, every cluster exactly once.
    #[arg(long)]
    tour: PathBuf,
}

/// The instance as the planner sees it. The total AoI of a tour is the sum over its legs of
/// the packets on board times the leg's time (hover, then fly on), minus `aoi_offset_s`.
#[derive(Serialize)]
struct Candidates {
    speed_mps: f64,
    start_m: [f64; 2],
    departure_m: [f64; 2],
    packets_on_board: f64,
    aoi_offset_s: f64,
    clusters: Vec<CandidateCluster>,
}

#[derive(Serialize)]
struct CandidateCluster {
    id: u32,
    node_count: u32,
    candidates: Vec<Candidate>,
}

#[derive(Serialize)]
struct Candidate {
    /// The global index a tour names it by.
    index: usize,
    x_m: f64,
    y_m: f64,
    hover_s: f64,
}

#[derive(Deserialize)]
struct TourFile {
    points: Vec<usize>,
}

fn problem(
    instance: &std::path::Path,
    params_file: Option<&std::path::Path>,
) -> anyhow::Result<Problem> {
    let params = load_params(params_file)?;
    let instance = Instance::from_json_file(instance)?;
    Ok(Problem::new(&instance, &params)?)
}

pub fn candidates(args: CandidatesArgs) -> anyhow::Result<ExitCode> {
    let problem = problem(&args.instance, args.params_file.as_deref())?;
    let k = problem.candidates_per_cluster;
    let clusters = problem
        .clusters
        .iter()
        .enumerate()
        .map(|(m, site)| CandidateCluster {
            id: site.id,
            node_count: site.node_count,
            candidates: (m * k..(m + 1) * k)
                .map(|p| Candidate {
                    index: p,
                    x_m: problem.candidate_x_m[p],
                    y_m: problem.candidate_y_m[p],
                    hover_s: problem.candidate_hover_s[p],
                })
                .collect(),
        })
        .collect();
    let candidates = Candidates {
        speed_mps: problem.speed_mps,
        start_m: [problem.start_in_map.x, problem.start_in_map.y],
        departure_m: [problem.departure_in_map.x, problem.departure_in_map.y],
        packets_on_board: problem.packets_on_board,
        aoi_offset_s: problem.aoi_offset_s,
        clusters,
    };
    write_output(args.out.as_deref(), &serde_json::to_string(&candidates)?)?;
    Ok(ExitCode::SUCCESS)
}

pub fn score(args: ScoreArgs) -> anyhow::Result<ExitCode> {
    let problem = problem(&args.instance, args.params_file.as_deref())?;
    let text = std::fs::read_to_string(&args.tour)
        .with_context(|| format!("{}: cannot read", args.tour.display()))?;
    let tour: TourFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a tour (`{{\"points\": [...]}}`)",
            args.tour.display()
        )
    })?;
    let mut visited = vec![false; problem.cluster_count()];
    for &p in &tour.points {
        anyhow::ensure!(
            p < problem.candidate_count(),
            "{}: point {p} is not a candidate (there are {})",
            args.tour.display(),
            problem.candidate_count()
        );
        let cluster = problem.cluster_of(p);
        anyhow::ensure!(
            !std::mem::replace(&mut visited[cluster], true),
            "{}: cluster {} is visited twice",
            args.tour.display(),
            problem.clusters[cluster].id
        );
    }
    if let Some(missing) = visited.iter().position(|&v| !v) {
        anyhow::bail!(
            "{}: cluster {} is not visited",
            args.tour.display(),
            problem.clusters[missing].id
        );
    }
    let metrics = evaluate(
        &problem,
        tour.points
            .iter()
            .map(|&p| Visit::at_candidate(&problem, p)),
    );
    let scored = serde_json::json!({
        "total_aoi_s": metrics.total_aoi_s,
        "mission_time_s": metrics.mission_time_s,
    });
    write_output(None, &scored.to_string())?;
    Ok(ExitCode::SUCCESS)
}
