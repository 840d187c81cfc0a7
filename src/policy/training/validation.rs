//! The fixed validation set of a run and its exact optima (the yardstick of the gap).

use super::*;

/// Validation segments draw from their own stream of the instance's seed.
const VALIDATION_SEGMENT_STREAM: u64 = 1 << 40;

/// The validation set: instances `gen --seed 900000 + i`; with missions in progress in training,
/// odd ones are missions in progress; with segments, every third one is a segment instead.
pub(super) fn validation_problems(
    config: &TrainingConfig,
    params: &Params,
) -> Result<Vec<Problem>, TrainingError> {
    let distribution = InstanceDistribution::default();
    let (clusters, max_packets) = (config.validation_clusters, config.max_packets_on_board);
    (0..config.validation_instances as u64)
        .map(|i| {
            let seed = VALIDATION_SEED + i;
            if config.segment_fraction > 0.0 && i % 3 == 2 {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(VALIDATION_SEGMENT_STREAM);
                let source_max = config.segment_source_max_clusters;
                return Ok(segments::draw_segment(
                    clusters, source_max, params, &mut rng,
                )?);
            }
            let instance = match config.mid_mission_fraction > 0.0 && i % 2 == 1 {
                true => distribution.generate_mid_mission(clusters, max_packets, seed),
                false => distribution.generate(clusters, seed),
            };
            Ok(Problem::new(&instance, params)?)
        })
        .collect()
}

/// The optimal total AoI of every validation instance, where `exact` can afford it.
pub(super) fn exact_reference(
    config: &TrainingConfig,
    validation: &[&Problem],
    params: &Params,
    progress: &dyn Observer,
) -> Option<Vec<f64>> {
    if config.validation_clusters > 12 {
        return None;
    }
    let solver = ExactSolver {
        max_clusters: params.planner.exact_max_clusters,
    };
    let hidden = Progress::hidden();
    progress.reset("exact reference", validation.len() as u64);
    validation
        .iter()
        .map(|problem| {
            let mut context = SolveContext::new(params, &hidden);
            let tour = solver.solve(problem, &mut context).ok()?;
            progress.inc(1);
            Some(tour.total_aoi_s(problem))
        })
        .collect()
}
