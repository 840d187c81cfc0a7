use super::*;
use crate::evaluation::total_aoi_of_points_s;
use crate::instance::InstanceDistribution;
use crate::params::Params;
use crate::solvers::tests::{assert_valid_tour, solve_with};
use crate::solvers::SolveContext;

#[test]
fn window_cost_equals_full_evaluation() {
    let distribution = InstanceDistribution::default();
    for instance in [
        distribution.generate(12, 21),
        distribution.generate_mid_mission(12, 300, 21),
    ] {
        window_cost_equals_full_evaluation_for(
            &Problem::new(&instance, &Params::default()).unwrap(),
        );
    }
}

fn window_cost_equals_full_evaluation_for(problem: &Problem) {
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let tour = random_tour(problem, &mut rng);
    let mut descent = Descent::new(12);
    descent.prepare(problem, &tour);
    let cases = [
        (0, 11, vec![Stretch::new(0, 11, true)]),
        (0, 3, vec![Stretch::forward(2, 3), Stretch::new(0, 1, true)]),
        (
            4,
            9,
            vec![Stretch::new(8, 9, false), Stretch::forward(4, 7)],
        ),
        (
            10,
            11,
            vec![Stretch::forward(11, 11), Stretch::forward(10, 10)],
        ),
        (
            3,
            7,
            vec![
                Stretch::forward(7, 7),
                Stretch::forward(4, 6),
                Stretch::forward(3, 3),
            ],
        ),
    ];
    for (lo, hi, stretches) in cases {
        let mut changed = tour[..lo].to_vec();
        for s in &stretches {
            let part = &tour[s.first..=s.last];
            if s.reversed {
                changed.extend(part.iter().rev());
            } else {
                changed.extend_from_slice(part);
            }
        }
        changed.extend_from_slice(&tour[hi + 1..]);
        let full = total_aoi_of_points_s(problem, &changed) + problem.aoi_offset_s;
        let windowed = descent.cost_with_window(problem, &tour, lo, hi, &stretches);
        assert!(
            (full - windowed).abs() < 1e-9 * full,
            "{lo}..={hi}: {full} vs {windowed}"
        );
    }
}

#[test]
fn candidate_lists_pick_sorted_windows_of_near_heads_on_long_tours_only() {
    let params = Params::default();
    let short = Problem::new(
        &InstanceDistribution::default().generate(CANDIDATE_LISTS_MIN_VISITS, 3),
        &params,
    )
    .unwrap();
    let start = nearest_neighbour_tour(&short);
    assert_eq!(
        descend_near(&short, start.clone()),
        descend(&short, start),
        "a short tour tries every window"
    );

    let long = Problem::new(&InstanceDistribution::default().generate(100, 3), &params).unwrap();
    let tour = nearest_neighbour_tour(&long);
    let mut descent = Descent::new(100);
    descent.run(&long, tour.clone(), Windows::NearHeads, false);
    descent.prepare(&long, &tour);
    let mut tried = 0;
    for lo in 0..100 {
        descent.window_ends(&long, &tour, lo);
        let ends = &descent.ends;
        assert!(ends.windows(2).all(|w| w[0] < w[1]), "{lo}: {ends:?}");
        assert!(ends.iter().all(|&hi| hi > lo && hi < 100), "{lo}: {ends:?}");
        if lo < 99 {
            assert!(
                ends.contains(&(lo + 1)) && ends.contains(&99),
                "{lo}: {ends:?}"
            );
        }
        // Every near head of the start, as the window's end, is tried.
        for &near in descent
            .nearest_heads
            .as_ref()
            .unwrap()
            .of_cluster(long.cluster_of(tour[lo]))
        {
            let at = descent.position[near];
            assert!(at <= lo || ends.contains(&at), "{lo}: {near} at {at}");
        }
        tried += ends.len();
    }
    assert!(tried < 100 * 99 / 4, "{tried} windows: not a restriction");

    let descended = descend_near(&long, tour.clone());
    let mut clusters: Vec<usize> = descended.iter().map(|&p| long.cluster_of(p)).collect();
    clusters.sort_unstable();
    assert_eq!(clusters, (0..100).collect::<Vec<_>>());
    assert!(total_aoi_of_points_s(&long, &descended) < total_aoi_of_points_s(&long, &tour));
}

#[test]
fn beats_the_nearest_neighbour_start() {
    let params = Params::default();
    let instance = InstanceDistribution::default().generate(25, 5);
    let problem = Problem::new(&instance, &params).unwrap();
    let tour = solve_with(Strategy::LocalSearch, &params, &problem).unwrap();
    assert_valid_tour(&problem, &tour);
    let start = total_aoi_of_points_s(&problem, &nearest_neighbour_tour(&problem));
    assert!(tour.total_aoi_s(&problem) < start);
}

#[test]
fn sums_kept_up_through_point_moves_and_tour_changes_equal_the_evaluation() {
    let problem = Problem::new(
        &InstanceDistribution::default().generate_mid_mission(60, 300, 8),
        &Params::default(),
    )
    .unwrap();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
    let mut tour = random_tour(&problem, &mut rng);
    let mut descent = Descent::new(60);
    descent.prepare(&problem, &tour);
    let k = problem.candidates_per_cluster;
    for step in 0..200 {
        if step % 2 == 0 {
            let g = rand::Rng::gen_range(&mut rng, 0..60);
            let point = problem.cluster_of(tour[g]) * k + rand::Rng::gen_range(&mut rng, 0..k);
            descent.move_point(&problem, &mut tour, g, point);
        } else {
            // The tail of the tour shuffled, some of its points moved.
            let first_change = rand::Rng::gen_range(&mut rng, 0..60);
            let mut next = tour.clone();
            rand::seq::SliceRandom::shuffle(&mut next[first_change..], &mut rng);
            for p in next[first_change..].iter_mut().step_by(3) {
                *p = problem.cluster_of(*p) * k + rand::Rng::gen_range(&mut rng, 0..k);
            }
            descent.change_tour(&problem, &tour, &next, first_change);
            tour = next;
        }
        let full = total_aoi_of_points_s(&problem, &tour) + problem.aoi_offset_s;
        assert!(
            (descent.cost() - full).abs() < 1e-9 * full,
            "step {step}: {} vs {full}",
            descent.cost()
        );
        let mut fresh = Descent::new(60);
        fresh.prepare(&problem, &tour);
        assert_eq!(
            fresh.cost().to_bits(),
            descent.cost().to_bits(),
            "step {step}"
        );
    }
}

fn ils(kicks: usize, chains: usize) -> IteratedLocalSearchSolver {
    IteratedLocalSearchSolver { kicks, chains }
}

fn improve_with(
    solver: &IteratedLocalSearchSolver,
    problem: &Problem,
    start: &[usize],
    threads: usize,
) -> Tour {
    let progress = crate::progress::Progress::hidden();
    let mut context = SolveContext::new(&Params::default(), &progress);
    crate::parallel::with_threads(threads, || {
        solver.improve(
            problem,
            Tour {
                points: start.to_vec(),
            },
            &mut context,
        )
    })
}

#[test]
fn ils_plans_the_same_tour_on_any_number_of_cores_and_improves_on_its_start() {
    let distribution = InstanceDistribution::default();
    for (clusters, seed) in [(12, 4), (70, 5)] {
        let problem =
            Problem::new(&distribution.generate(clusters, seed), &Params::default()).unwrap();
        let start = random_tour(
            &problem,
            &mut <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed),
        );
        let solver = ils(400, 3);
        let one_core = improve_with(&solver, &problem, &start, 1);
        assert_valid_tour(&problem, &one_core);
        assert_eq!(one_core, improve_with(&solver, &problem, &start, 2));
        let descended = total_aoi_of_points_s(&problem, &descend_near(&problem, start.clone()));
        let found = one_core.total_aoi_s(&problem);
        assert!(found <= descended, "{clusters}: {found} > {descended}");
        // More kicks find at least as good a tour here, and the kicks did something.
        let longer = improve_with(&ils(4000, 3), &problem, &start, 2).total_aoi_s(&problem);
        assert!(longer <= found, "{clusters}: {longer} > {found}");
        if clusters > CANDIDATE_LISTS_MIN_VISITS {
            assert!(longer < descended, "{clusters}: kicks found nothing");
        }
    }
}

#[test]
fn ils_beats_the_local_search_of_the_same_start_on_a_long_tour() {
    // `ls` descends the whole tour after each kick, `ils` only around it: 3000 local kicks
    // find a better tour than 30 fruitless whole-tour ones in a row.
    let problem = Problem::new(
        &InstanceDistribution::default().generate(120, 9),
        &Params::default(),
    )
    .unwrap();
    let start = nearest_neighbour_tour(&problem);
    let ils_found = improve_with(&ils(3000, 2), &problem, &start, 2).total_aoi_s(&problem);
    let ls = LocalSearchSolver {
        time_limit: std::time::Duration::from_secs(600),
        max_stall: 30,
    };
    let progress = crate::progress::Progress::hidden();
    let mut context = SolveContext::new(&Params::default(), &progress);
    let ls_found = ls
        .improve(&problem, Tour { points: start }, &mut context)
        .total_aoi_s(&problem);
    assert!(ils_found < ls_found, "ils {ils_found} vs ls {ls_found}");
}

#[test]
fn ils_hands_out_improving_tours_at_epoch_ends_and_ends_in_the_plain_tour() {
    let problem = Problem::new(
        &InstanceDistribution::default().generate(80, 12),
        &Params::default(),
    )
    .unwrap();
    let start = nearest_neighbour_tour(&problem);
    let solver = ils(800, 2);
    let plain = improve_with(&solver, &problem, &start, 2);
    for checkpoints in [8, 3] {
        let mut handed_out: Vec<f64> = Vec::new();
        let mut calls = 0;
        let mut checkpoint = |tour: Option<&Tour>| {
            calls += 1;
            if let Some(tour) = tour {
                assert_valid_tour(&problem, tour);
                handed_out.push(tour.total_aoi_s(&problem));
            }
            std::ops::ControlFlow::Continue(())
        };
        let progress = crate::progress::Progress::hidden();
        let mut context = SolveContext::new(&Params::default(), &progress);
        context.anytime = Some(crate::solvers::Anytime {
            checkpoints,
            checkpoint: &mut checkpoint,
        });
        let last = solver.improve(
            &problem,
            Tour {
                points: start.clone(),
            },
            &mut context,
        );
        assert_eq!(last, plain, "{checkpoints} checkpoints");
        assert_eq!(calls, checkpoints.min(iterated::EPOCHS), "{checkpoints}");
        assert!(handed_out.len() >= 2, "{handed_out:?}");
        assert!(handed_out.windows(2).all(|w| w[1] < w[0]), "{handed_out:?}");
        assert!(plain.total_aoi_s(&problem) <= handed_out[handed_out.len() - 1]);
    }
}
