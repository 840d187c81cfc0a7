use super::super::tests::{problems, tiny_config};
use super::*;
use crate::model::Problem;

#[test]
fn shapes_and_masking() {
    let device = Device::flex();
    let config = tiny_config();
    let policy = config.init_seeded(&device, 0);
    let problems = problems(5, 3, 7);
    let refs: Vec<&Problem> = problems.iter().collect();
    let features = FeatureBatch::new(&config.feature_scales(), &refs, &device).unwrap();
    assert_eq!(features.clusters.dims(), [3, 5, 79]);
    assert_eq!(features.start.dims(), [3, 1, 3]);
    let encoded = policy.encode(features);
    assert_eq!((encoded.batch(), encoded.clusters()), (3, 5));
    assert_eq!(encoded.tokens.dims(), [3, 6, 16]);
    assert_eq!(encoded.pointer_keys.dims(), [3, 16, 5]);

    let mut state = policy.start_decoding(&encoded);
    let mut visited = vec![false; 15];
    visited[2] = true; // row 0 has visited cluster 2
    visited[5 + 4] = true; // row 1 has visited cluster 4
    let log_probs = policy.step(&encoded, &mut state, &visited);
    assert_eq!(log_probs.dims(), [3, 5]);
    let probs: Vec<f32> = log_probs.exp().into_data().try_to_vec().unwrap();
    for row in 0..3 {
        let sum: f32 = probs[row * 5..(row + 1) * 5].iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "row {row} sums to {sum}");
    }
    assert!(probs[2] < 1e-30 && probs[5 + 4] < 1e-30, "{probs:?}");
    assert!(probs
        .iter()
        .enumerate()
        .all(|(i, &p)| visited[i] || p > 0.0));

    policy.advance(&encoded, &mut state, &[0, 1, 2]);
    assert_eq!(state.next_token.dims(), [3, 1, 16]);
    let second = policy.step(&encoded, &mut state, &visited);
    assert_eq!(second.dims(), [3, 5]);
    let kv = state.history[0].as_ref().unwrap();
    assert_eq!(
        kv.keys.dims(),
        [3, 2, 2, 8],
        "two tokens consumed, two heads of 8"
    );
}

#[test]
fn a_state_conditioned_model_reads_the_landing_point_and_the_packets_on_board() {
    let device = Device::flex();
    let config = tiny_config().with_packets_on_board_scale(Some(300.0));
    let policy = config.init_seeded(&device, 0);
    let distribution = crate::instance::InstanceDistribution::default();
    let params = crate::Params::default();
    let in_flight = |packets| {
        let mut instance = distribution.generate(5, 1);
        instance.uav = Some(crate::instance::UavState {
            x: 600.0,
            y: 900.0,
            packets_on_board: packets,
            ..Default::default()
        });
        Problem::new(&instance, &params).unwrap()
    };
    let (light, heavy) = (in_flight(0), in_flight(150));
    let features = FeatureBatch::new(&config.feature_scales(), &[&light, &heavy], &device).unwrap();
    let start: Vec<f32> = features.start.clone().into_data().try_to_vec().unwrap();
    assert_eq!(
        start,
        vec![0.2, 0.3, 0.0, 0.0, 0.0, 0.0, 0.2, 0.3, 0.0, 0.0, 0.0, 0.5]
    );
    // What is on board changes the first choice's distribution.
    let encoded = policy.encode(features);
    let mut state = policy.start_decoding(&encoded);
    let first: Vec<f32> = policy
        .step(&encoded, &mut state, &[false; 10])
        .into_data()
        .try_to_vec()
        .unwrap();
    assert_ne!(first[..5], first[5..]);
    // An unconditioned model reads only where the UAV is.
    let unconditioned = FeatureBatch::new(&tiny_config().feature_scales(), &[&light], &device);
    assert_eq!(unconditioned.unwrap().start.dims(), [1, 1, 3]);
}

#[test]
fn a_local_step_chooses_only_among_the_nearest_open_clusters() {
    let device = Device::flex();
    let config = tiny_config().with_neighbourhood(Some(2));
    let policy = config.init_seeded(&device, 0);
    let problems = problems(6, 1, 3);
    let problem = &problems[0];
    let features = FeatureBatch::new(&config.feature_scales(), &[problem], &device).unwrap();
    let encoded = policy.encode(features);
    let mut state = policy.start_decoding(&encoded);
    let distance_from = |point: nalgebra::Point2<f64>, cluster: usize| {
        (problem.clusters[cluster].head_in_map - point).norm()
    };
    let expected_open = |from: nalgebra::Point2<f64>, visited: &[bool]| {
        let mut open: Vec<usize> = (0..6).filter(|&c| !visited[c]).collect();
        open.sort_by(|&a, &b| distance_from(from, a).total_cmp(&distance_from(from, b)));
        open.truncate(2);
        open.sort_unstable();
        open
    };
    let choosable = |log_probs: Tensor<2>| -> Vec<usize> {
        let probs: Vec<f32> = log_probs.exp().into_data().try_to_vec().unwrap();
        (0..6).filter(|&c| probs[c] > 1e-30).collect()
    };
    // The first choice is free.
    let mut visited = [false; 6];
    let first = policy.step(&encoded, &mut state, &visited);
    assert_eq!(choosable(first), [0, 1, 2, 3, 4, 5]);
    visited[4] = true;
    policy.advance(&encoded, &mut state, &[4]);
    let second = policy.step(&encoded, &mut state, &visited);
    let at_four = problem.clusters[4].head_in_map;
    assert_eq!(choosable(second), expected_open(at_four, &visited));
}

#[test]
fn the_paper_size_is_expressible() {
    let config = PolicyConfig::new()
        .with_d_model(512)
        .with_encoder_layers(6)
        .with_feed_forward(2048);
    let policy = config.init(&Device::flex());
    assert!(policy.num_params() > 20_000_000, "{}", policy.num_params());
}
