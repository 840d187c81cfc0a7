use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::super::decoding::{decode_orders, Choice};
use super::super::tests::{problems, tiny_config};
use super::*;

/// The CPU form's log probabilities equal burn's, step after step, for several rows per
/// instance with different visited clusters.
fn same_function(trained: &TrainedPolicy, clusters: usize) {
    let cpu = CpuPolicy::from_trained(trained);
    let problems = problems(clusters, 2, 21);
    let refs: Vec<&Problem> = problems.iter().collect();
    let rows = 3;
    let burn_encoded = trained.encode(&refs).unwrap().with_rows_per_instance(rows);
    let cpu_encoded = cpu.encode(&refs).unwrap().with_rows_per_instance(rows);
    let network = &trained.network;
    let (mut burn_state, mut cpu_state) = (
        network.start_decoding(&burn_encoded),
        cpu.start_decoding(&cpu_encoded),
    );
    let batch = 2 * rows;
    let mut visited = vec![false; batch * clusters];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for step in 0..clusters - 1 {
        let expected = network
            .step(&burn_encoded, &mut burn_state, &visited)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        let found = cpu.step(&cpu_encoded, &mut cpu_state, &visited);
        for (i, (e, f)) in expected.iter().zip(&found).enumerate() {
            // Clusters a step may not choose (visited, or outside a local model's
            // neighbourhood) are near `MASKED_SCORE` in both, where an f32 ulp is 1e-3.
            let blocked = |p: f32| p < MASKED_SCORE as f32 / 2.0;
            assert_eq!(
                blocked(*e),
                blocked(*f),
                "step {step}, entry {i}: {e} vs {f}"
            );
            if !blocked(*e) {
                assert!((e - f).abs() < 1e-4, "step {step}, entry {i}: {e} vs {f}");
            }
        }
        // Each row visits a random open cluster next.
        let chosen: Vec<usize> = (0..batch)
            .map(|row| {
                let open: Vec<usize> = (0..clusters)
                    .filter(|&c| !visited[row * clusters + c])
                    .collect();
                open[rng.gen_range(0..open.len())]
            })
            .collect();
        for (row, &cluster) in chosen.iter().enumerate() {
            visited[row * clusters + cluster] = true;
        }
        network.advance(&burn_encoded, &mut burn_state, &chosen);
        cpu.advance(&cpu_encoded, &mut cpu_state, &chosen);
    }
    let burn_greedy = decode_orders(network, &trained.encode(&refs).unwrap(), Choice::Greedy);
    let cpu_greedy = decode_orders(&cpu, &cpu.encode(&refs).unwrap(), Choice::Greedy);
    assert_eq!(burn_greedy, cpu_greedy);
}

#[test]
fn exp_and_tanh_are_accurate() {
    for i in -1000..=1000 {
        let x = i as f32 * 0.087;
        let exact = f64::from(x).exp();
        let relative = (f64::from(exp(x)) - exact).abs() / exact;
        assert!(relative < 3e-7, "exp({x}): {} vs {exact}", exp(x));
        let exact = f64::from(x).tanh();
        assert!((f64::from(tanh(x)) - exact).abs() < 3e-7, "tanh({x})");
    }
    assert_eq!(exp(-87.31), 0.0);
    assert_eq!(exp(MASKED_SCORE as f32), 0.0);
    assert!(exp(-87.29) > 0.0);
}

#[test]
fn the_cpu_form_computes_the_burn_networks_function() {
    let device = crate::policy::device(crate::params::PolicyDevice::Cpu).unwrap();
    for config in [
        tiny_config(),
        tiny_config().with_packets_on_board_scale(Some(300.0)),
        // Local decoding, with a window short enough to move its tokens to the front once.
        tiny_config()
            .with_neighbourhood(Some(3))
            .with_decoder_window(Some(3)),
    ] {
        same_function(&TrainedPolicy::initialised(config, &device, 7), 9);
    }
    same_function(&TrainedPolicy::embedded(&device).unwrap(), 12);
    let reconstruction =
        TrainedPolicy::from_embedded(&super::super::model::RECONSTRUCTION_MODEL, &device);
    same_function(&reconstruction.unwrap(), 20);
}
