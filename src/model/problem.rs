//! One instance with every per-cluster quantity precomputed: candidate points, their hover times
//! and the constants of the objective.

use nalgebra::Point2;

use super::candidates::candidate_offsets;
use super::channel::Channel;
use super::energy::PowerModel;
use crate::instance::Instance;
use crate::params::Params;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProblemError {
    #[error(
        "infeasible: the SNR straight above a cluster head is {snr_at_head_db:.2} dB, below \
         snr_threshold_db = {threshold_db} dB, so no hover point can receive its data"
    )]
    Infeasible {
        snr_at_head_db: f64,
        threshold_db: f64,
    },
}

/// A cluster as the solvers see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterSite {
    pub id: u32,
    pub head_in_map: Point2<f64>,
    pub node_count: u32,
}

#[derive(Debug, Clone)]
pub struct Problem {
    /// The base `c0`, where every mission lands (and, before take-off, starts).
    pub start_in_map: Point2<f64>,
    /// Where the UAV is now, `u` (the base before take-off).
    pub departure_in_map: Point2<f64>,
    /// B, the packets on board now; every leg's weight is raised by it.
    pub packets_on_board: f64,
    /// A, the sum of the ages of the packets on board now (s).
    pub age_on_board_s: f64,
    /// A_max, the age of the oldest packet on board now (s).
    pub oldest_age_on_board_s: f64,
    pub height_m: f64,
    pub speed_mps: f64,
    /// R*, the radius of every hover disk (m).
    pub hover_radius_m: f64,
    /// The largest distance of any candidate from its head (< R*), for search bounds.
    pub candidate_reach_m: f64,
    pub clusters: Vec<ClusterSite>,
    /// Candidates per cluster; candidate `c` of cluster `m` has the global index `m * K + c`.
    pub candidates_per_cluster: usize,
    /// Global candidate positions, x and y apart so inner loops vectorise.
    pub candidate_x_m: Vec<f64>,
    pub candidate_y_m: Vec<f64>,
    /// Hover time T_hov of each global candidate (s).
    pub candidate_hover_s: Vec<f64>,
    /// Energy of the hover at each global candidate: P_hov T_hov + P_com N L / r (J).
    pub candidate_energy_j: Vec<f64>,
    /// P_mov(v) at the flight speed: flight energy is this times the flight time (W).
    pub flight_power_w: f64,
    /// E_b, what the UAV may spend until it lands (spec, *Energy budgets*); `None`: unlimited.
    /// Only the budget layer (`solvers::budget`) reads it: the strategies plan without it.
    pub energy_budget_j: Option<f64>,
    /// The constant the total AoI subtracts from the weighted leg times:
    /// tau * sum N (N - 1) / 2 - A, with A the sum of the ages on board (s).
    pub aoi_offset_s: f64,
    pub channel: Channel,
    pub power: PowerModel,
    pub node_collection_time_s: f64,
    pub packet_size_bit: f64,
}

impl Problem {
    pub fn new(instance: &Instance, params: &Params) -> Result<Self, ProblemError> {
        let channel = Channel::new(params);
        let hover_radius_m = channel.hover_radius_m().ok_or(ProblemError::Infeasible {
            snr_at_head_db: channel.snr_db(0.0),
            threshold_db: params.model.snr_threshold_db,
        })?;
        let offsets = candidate_offsets(hover_radius_m, params.model.grid_cells_per_side);
        let clusters: Vec<ClusterSite> = instance
            .clusters
            .iter()
            .map(|c| ClusterSite {
                id: c.id,
                head_in_map: Point2::new(c.x, c.y),
                node_count: c.node_count,
            })
            .collect();
        let uav = instance.uav_state();
        let mut problem = Self {
            start_in_map: Point2::new(instance.start.x, instance.start.y),
            departure_in_map: Point2::new(uav.x, uav.y),
            packets_on_board: f64::from(uav.packets_on_board),
            age_on_board_s: uav.age_on_board_s,
            oldest_age_on_board_s: uav.oldest_age_on_board_s,
            height_m: params.model.height_m,
            speed_mps: params.model.speed_mps,
            hover_radius_m,
            candidate_reach_m: offsets.iter().map(|o| o.norm()).fold(0.0, f64::max),
            candidates_per_cluster: offsets.len(),
            candidate_x_m: Vec::with_capacity(clusters.len() * offsets.len()),
            candidate_y_m: Vec::with_capacity(clusters.len() * offsets.len()),
            candidate_hover_s: Vec::with_capacity(clusters.len() * offsets.len()),
            candidate_energy_j: Vec::with_capacity(clusters.len() * offsets.len()),
            flight_power_w: PowerModel::new(params).flight_power_w(params.model.speed_mps),
            energy_budget_j: uav.energy_budget_j,
            aoi_offset_s: 0.0,
            channel,
            power: PowerModel::new(params),
            node_collection_time_s: params.model.node_collection_time_s,
            packet_size_bit: params.model.packet_size_bit,
            clusters,
        };
        for site in &problem.clusters {
            for offset in &offsets {
                let hover_s = problem.hover_time_s_at_distance(site.node_count, offset.norm());
                // As `evaluation::evaluate` counts it, so that both add the same numbers.
                let upload_s =
                    hover_s - f64::from(site.node_count) * problem.node_collection_time_s;
                problem.candidate_x_m.push(site.head_in_map.x + offset.x);
                problem.candidate_y_m.push(site.head_in_map.y + offset.y);
                problem.candidate_hover_s.push(hover_s);
                problem.candidate_energy_j.push(
                    problem.power.hover_power_w() * hover_s + problem.power.comm_power_w * upload_s,
                );
            }
        }
        let all: Vec<usize> = (0..problem.cluster_count()).collect();
        problem.aoi_offset_s = problem.sampling_offset_s(&all) - uav.age_on_board_s;
        Ok(problem)
    }

    /// A stretch of a tour as a mission of its own (spec, *Missions in progress*): the
    /// `clusters` (indices of `self`) flown from `departure_in_map` with `packets_on_board`
    /// packets collected before them, landing at `landing_in_map` (the next visit's hover point,
    /// or the base). With every other visit kept, re-ordering the stretch changes the total AoI
    /// of `self` by exactly what it changes the subproblem's: the legs before and after it keep
    /// their packets and times. The ages on board are left out (they are a constant here), and
    /// so is the budget: a stretch has no budget of its own.
    pub(crate) fn subproblem(
        &self,
        clusters: &[usize],
        departure_in_map: Point2<f64>,
        landing_in_map: Point2<f64>,
        packets_on_board: f64,
    ) -> Problem {
        let k = self.candidates_per_cluster;
        let pick = |values: &[f64]| -> Vec<f64> {
            clusters
                .iter()
                .flat_map(|&c| values[c * k..(c + 1) * k].iter().copied())
                .collect()
        };
        let mut sub = Problem {
            start_in_map: landing_in_map,
            departure_in_map,
            packets_on_board,
            age_on_board_s: 0.0,
            oldest_age_on_board_s: 0.0,
            clusters: clusters.iter().map(|&c| self.clusters[c]).collect(),
            candidate_x_m: pick(&self.candidate_x_m),
            candidate_y_m: pick(&self.candidate_y_m),
            candidate_hover_s: pick(&self.candidate_hover_s),
            candidate_energy_j: pick(&self.candidate_energy_j),
            energy_budget_j: None,
            aoi_offset_s: 0.0,
            ..*self
        };
        sub.aoi_offset_s = sub.sampling_offset_s(&(0..clusters.len()).collect::<Vec<_>>());
        sub
    }

    /// tau * sum N (N - 1) / 2 over `clusters`: within a hover the n-th packet is sampled
    /// (n - 1) tau after the first, so it is that much younger on landing (s).
    pub(crate) fn sampling_offset_s(&self, clusters: &[usize]) -> f64 {
        let pairs: f64 = clusters
            .iter()
            .map(|&c| {
                let n = f64::from(self.clusters[c].node_count);
                n * (n - 1.0) / 2.0
            })
            .sum();
        self.node_collection_time_s * pairs
    }

    pub fn cluster_count(&self) -> usize {
        self.clusters.len()
    }

    pub fn candidate_count(&self) -> usize {
        self.candidate_x_m.len()
    }

    /// The cluster a global candidate index belongs to.
    pub fn cluster_of(&self, candidate: usize) -> usize {
        candidate / self.candidates_per_cluster
    }

    pub(crate) fn candidate_in_map(&self, candidate: usize) -> Point2<f64> {
        Point2::new(self.candidate_x_m[candidate], self.candidate_y_m[candidate])
    }

    /// Flight time between two global candidates (s).
    pub(crate) fn flight_time_s(&self, from: usize, to: usize) -> f64 {
        let dx = self.candidate_x_m[from] - self.candidate_x_m[to];
        let dy = self.candidate_y_m[from] - self.candidate_y_m[to];
        (dx * dx + dy * dy).sqrt() / self.speed_mps
    }

    /// Flight time from a global candidate back to the start point (s).
    pub(crate) fn return_time_s(&self, from: usize) -> f64 {
        (self.candidate_in_map(from) - self.start_in_map).norm() / self.speed_mps
    }

    /// Flight time from where the UAV is now to a global candidate (s).
    pub(crate) fn departure_time_s(&self, to: usize) -> f64 {
        (self.candidate_in_map(to) - self.departure_in_map).norm() / self.speed_mps
    }

    /// The weighted cost of the first flight, B * T_fly(u, p_1): zero before take-off.
    pub(crate) fn departure_cost_s(&self, to: usize) -> f64 {
        self.packets_on_board * self.departure_time_s(to)
    }

    /// Hover at candidate `from`, then fly to candidate `to` (`None`: back to the start) (s).
    pub(crate) fn leg_time_s(&self, from: usize, to: Option<usize>) -> f64 {
        self.candidate_hover_s[from]
            + match to {
                Some(to) => self.flight_time_s(from, to),
                None => self.return_time_s(from),
            }
    }

    /// The energy of flying from where the UAV is now straight to the base (J): the least any
    /// plan needs.
    pub(crate) fn way_home_energy_j(&self) -> f64 {
        self.flight_power_w * (self.departure_in_map - self.start_in_map).norm() / self.speed_mps
    }

    /// Time to move `node_count` packets up from a head at horizontal distance `horizontal_m`.
    fn upload_time_s_at_distance(&self, node_count: u32, horizontal_m: f64) -> f64 {
        f64::from(node_count) * self.packet_size_bit / self.channel.rate_bps(horizontal_m)
    }

    /// Hover time T_hov = N tau + N L / r(R) (eq. 6).
    pub(crate) fn hover_time_s_at_distance(&self, node_count: u32, horizontal_m: f64) -> f64 {
        f64::from(node_count) * self.node_collection_time_s
            + self.upload_time_s_at_distance(node_count, horizontal_m)
    }

    /// The stretch `range` of the tour `order` (clusters in visiting order) as a mission of its
    /// own (`subproblem`): departing from visit `range.start - 1` (or where the UAV departs),
    /// landing at visit `range.end` (or the base), with what is on board plus the packets of
    /// the visits before it. `position_of_visit(i)` is where visit `i` is (its head, or its
    /// hover point).
    pub(crate) fn stretch_of_tour(
        &self,
        order: &[usize],
        range: std::ops::Range<usize>,
        position_of_visit: impl Fn(usize) -> Point2<f64>,
    ) -> Problem {
        let departure = match range.start {
            0 => self.departure_in_map,
            first => position_of_visit(first - 1),
        };
        let landing = match range.end == order.len() {
            true => self.start_in_map,
            false => position_of_visit(range.end),
        };
        let packets = self
            .cumulative_packets(order[..range.start].iter().copied())
            .last()
            .copied()
            .unwrap_or(self.packets_on_board);
        self.subproblem(&order[range], departure, landing, packets)
    }

    /// The packets on board after each visit of `order`: B + W_g, W_g = N_pi(1) + ... + N_pi(g).
    pub(crate) fn cumulative_packets(&self, order: impl IntoIterator<Item = usize>) -> Vec<f64> {
        order
            .into_iter()
            .scan(self.packets_on_board, |packets, cluster| {
                *packets += f64::from(self.clusters[cluster].node_count);
                Some(*packets)
            })
            .collect()
    }

    /// Whether `point_in_map` lies in the hover disk of `cluster` (with a micrometre of slack).
    pub(crate) fn is_in_disk(&self, cluster: usize, point_in_map: Point2<f64>) -> bool {
        (point_in_map - self.clusters[cluster].head_in_map).norm() <= self.hover_radius_m + 1e-6
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::{Cluster, PlanarPoint};
    use crate::params::ModelParams;

    #[test]
    fn infeasible_threshold_is_reported() {
        let instance = Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: vec![Cluster {
                id: 0,
                x: 10.0,
                y: 0.0,
                node_count: 5,
            }],
            uav: None,
            uavs: None,
        };
        let params = Params {
            model: ModelParams {
                snr_threshold_db: 60.0,
                ..ModelParams::default()
            },
            ..Params::default()
        };
        let err = Problem::new(&instance, &params).unwrap_err();
        assert!(err.to_string().contains("snr_threshold_db = 60"), "{err}");
    }
}
