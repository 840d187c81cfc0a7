use super::*;
use crate::evaluation::total_aoi_of_points_s;
use crate::instance::InstanceDistribution;
use crate::params::Params;
use crate::solvers::tests::{assert_valid_tour, solve_with};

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
