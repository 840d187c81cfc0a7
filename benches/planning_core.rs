//! Speed of the planning core and the transformer: `cargo bench --bench planning_core` (figures
//! in docs/BENCHMARKS.md); `-- solve/sampling` runs one group.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uav_aoi_planner::hover_selection::{select_layered_dp, select_weighted_astar};
use uav_aoi_planner::instance::InstanceDistribution;
use uav_aoi_planner::model::Problem;
use uav_aoi_planner::plan::build_solver;
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::solvers::{nearest_neighbour_order, SolveContext};
use uav_aoi_planner::{Params, Strategy};

const SEED: u64 = 2024;

fn problem(clusters: usize) -> Problem {
    let instance = InstanceDistribution::default().generate(clusters, SEED);
    Problem::new(&instance, &Params::default()).expect("default parameters are feasible")
}

fn bench_strategy(c: &mut Criterion, strategy: Strategy, sizes: &[usize], samples: usize) {
    let params = Params::default();
    let solver = build_solver(strategy, &params).expect("the strategy builds");
    let progress = Progress::hidden();
    let mut group = c.benchmark_group(format!("solve/{strategy}"));
    group.sample_size(samples);
    for &clusters in sizes {
        let problem = problem(clusters);
        group.bench_with_input(
            BenchmarkId::from_parameter(clusters),
            &problem,
            |b, problem| {
                b.iter(|| {
                    let mut context = SolveContext::new(&params, &progress);
                    black_box(solver.solve(problem, &mut context).expect("solvable"))
                })
            },
        );
    }
    group.finish();
}

/// Hover points for a random order, and for the nearest-neighbour order (short legs, like the
/// tours a trained network samples, on which A*'s bound is loosest).
fn hover_selection(c: &mut Criterion) {
    let mut group = c.benchmark_group("hover_selection");
    for clusters in [45, 100, 200] {
        let problem = problem(clusters);
        let mut random: Vec<usize> = (0..clusters).collect();
        random.shuffle(&mut ChaCha8Rng::seed_from_u64(SEED));
        let orders = [
            ("random", random),
            ("nearest", nearest_neighbour_order(&problem)),
        ];
        for (kind, order) in &orders {
            let id = |selection: &str| BenchmarkId::new(format!("{kind}/{selection}"), clusters);
            group.bench_with_input(id("layered_dp"), order, |b, order| {
                b.iter(|| black_box(select_layered_dp(&problem, order)))
            });
            for weight in [1.0, 1.5, 3.0] {
                let selection = format!("astar_w={weight}");
                group.bench_with_input(id(&selection), order, |b, order| {
                    b.iter(|| black_box(select_weighted_astar(&problem, order, weight)))
                });
            }
        }
    }
    group.finish();
}

fn solvers(c: &mut Criterion) {
    bench_strategy(c, Strategy::Exact, &[10, 12], 10);
    bench_strategy(c, Strategy::LocalSearch, &[10, 25, 45], 10);
    bench_strategy(c, Strategy::SimulatedAnnealing, &[10, 25, 45], 20);
    bench_strategy(c, Strategy::Genetic, &[10, 25, 45], 10);
}

/// The shipped transformer with the default widths (sampling 1280, beam 100), hover points and
/// the choice of the best tour included.
fn transformer(c: &mut Criterion) {
    bench_strategy(c, Strategy::Greedy, &[10, 25, 45], 50);
    bench_strategy(c, Strategy::Sampling, &[10, 25, 45], 10);
    bench_strategy(c, Strategy::Beam, &[10, 25, 45], 10);
}

/// The shipped pointer network (Ptr-A*), sampling width 1280 as the transformer's.
fn pointer_network(c: &mut Criterion) {
    bench_strategy(c, Strategy::PointerGreedy, &[10, 25, 45], 50);
    bench_strategy(c, Strategy::PointerSampling, &[10, 25, 45], 10);
}

criterion_group!(
    benches,
    hover_selection,
    solvers,
    transformer,
    pointer_network
);
criterion_main!(benches);
