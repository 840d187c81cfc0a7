//! The packets a UAV carries: what its `uav_state` says is on board, from the hovers it made.

use nalgebra::Point2;

use crate::interfaces::messages::{Header, Point, UavState};

/// The packets on board: how many, and the sum and minimum of the times they were sampled.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OnBoard {
    packets: u32,
    sampled_at_sum_s: f64,
    first_sampled_at_s: Option<f64>,
}

impl OnBoard {
    /// What a state says is on board at `clock_s`: `packets` whose ages sum to `age_sum_s`,
    /// the oldest `oldest_age_s` old (the times each was sampled are not kept, only their sum).
    pub(crate) fn from_state(
        packets: u32,
        age_sum_s: f64,
        oldest_age_s: f64,
        clock_s: f64,
    ) -> Self {
        Self {
            packets,
            sampled_at_sum_s: f64::from(packets) * clock_s - age_sum_s,
            first_sampled_at_s: (packets > 0).then_some(clock_s - oldest_age_s),
        }
    }

    /// Hovering from `hover_start_s` collects `node_count` packets, one every tau.
    pub fn collect(&mut self, node_count: u32, hover_start_s: f64, tau_s: f64) {
        let n = f64::from(node_count);
        self.packets += node_count;
        self.sampled_at_sum_s += n * hover_start_s + tau_s * n * (n - 1.0) / 2.0;
        self.first_sampled_at_s.get_or_insert(hover_start_s);
    }

    pub(crate) fn age_sum_s(&self, now_s: f64) -> f64 {
        f64::from(self.packets) * now_s - self.sampled_at_sum_s
    }

    /// The `uav_state` of a UAV at `point` at `clock_s` carrying these packets.
    pub fn state(
        &self,
        header: Header,
        point: Point2<f64>,
        clock_s: f64,
        collected: &[u32],
    ) -> UavState {
        UavState {
            header,
            position: Point {
                x: point.x,
                y: point.y,
                z: 0.0,
            },
            collected_cluster_ids: collected.to_vec(),
            packets_on_board: self.packets,
            age_on_board_s: self.age_sum_s(clock_s),
            oldest_age_on_board_s: self.oldest_age_s(clock_s),
            energy_remaining_j: f64::NAN,
        }
    }

    fn oldest_age_s(&self, now_s: f64) -> f64 {
        self.first_sampled_at_s.map_or(0.0, |first| now_s - first)
    }
}
