//! The air-to-ground channel between a cluster head and the UAV (paper eqs. 1-5).

use crate::params::Params;

/// The channel model, with every constant taken from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channel {
    height_m: f64,
    los_a: f64,
    los_b: f64,
    tx_power_dbm: f64,
    noise_power_dbm: f64,
    excess_loss_los_db: f64,
    excess_loss_nlos_db: f64,
    /// 4 pi f_c / c, so the free-space loss is 20 log10(this * d).
    free_space_factor_per_m: f64,
    bandwidth_hz: f64,
    snr_threshold_db: f64,
}

/// Bisection for R* stops when the bracket is narrower than this.
/// A hover disk this wide covers every map the bounds allow (`limits::MAX_MAP_EXTENT_M`), so
/// the radius search stops there, whatever power and threshold say.
const MAX_HOVER_RADIUS_M: f64 = 4.0 * crate::limits::MAX_MAP_EXTENT_M;

const RADIUS_TOLERANCE_M: f64 = 1e-9;

impl Channel {
    pub fn new(params: &Params) -> Self {
        Self {
            height_m: params.model.height_m,
            los_a: params.model.los_a,
            los_b: params.model.los_b,
            tx_power_dbm: 10.0 * (params.model.ch_tx_power_w * 1e3).log10(),
            noise_power_dbm: params.model.noise_power_dbm,
            excess_loss_los_db: params.model.excess_loss_los_db,
            excess_loss_nlos_db: params.model.excess_loss_nlos_db,
            free_space_factor_per_m: 4.0 * std::f64::consts::PI * params.model.carrier_frequency_hz
                / params.model.speed_of_light_mps,
            bandwidth_hz: params.model.bandwidth_hz,
            snr_threshold_db: params.model.snr_threshold_db,
        }
    }

    /// Mean path loss (dB) at horizontal distance `horizontal_m` from the head.
    fn mean_path_loss_db(&self, horizontal_m: f64) -> f64 {
        let slant_m = self.height_m.hypot(horizontal_m);
        let elevation_deg = self.height_m.atan2(horizontal_m).to_degrees();
        let p_los = 1.0 / (1.0 + self.los_a * (-self.los_b * (elevation_deg - self.los_a)).exp());
        20.0 * (self.free_space_factor_per_m * slant_m).log10()
            + p_los * self.excess_loss_los_db
            + (1.0 - p_los) * self.excess_loss_nlos_db
    }

    pub(crate) fn snr_db(&self, horizontal_m: f64) -> f64 {
        self.tx_power_dbm - self.noise_power_dbm - self.mean_path_loss_db(horizontal_m)
    }

    /// Shannon rate (bit/s) at horizontal distance `horizontal_m`.
    pub(crate) fn rate_bps(&self, horizontal_m: f64) -> f64 {
        let snr = 10f64.powf(self.snr_db(horizontal_m) / 10.0);
        self.bandwidth_hz * (1.0 + snr).log2()
    }

    /// R*: the largest horizontal distance at which the SNR still meets the threshold, or `None`
    /// when even the point straight above the head misses it.
    pub fn hover_radius_m(&self) -> Option<f64> {
        let meets = |r: f64| self.snr_db(r) >= self.snr_threshold_db;
        if !meets(0.0) {
            return None;
        }
        // The SNR falls monotonically with distance; grow the bracket until it misses.
        let mut inside = 0.0;
        let mut outside = self.height_m.max(1.0);
        while meets(outside) {
            if outside >= MAX_HOVER_RADIUS_M {
                return Some(MAX_HOVER_RADIUS_M);
            }
            inside = outside;
            outside *= 2.0;
        }
        // Bisection; it also stops when the bracket is two adjacent floats (large radii).
        while outside - inside > RADIUS_TOLERANCE_M {
            let middle = 0.5 * (inside + outside);
            if middle <= inside || middle >= outside {
                break;
            }
            if meets(middle) {
                inside = middle;
            } else {
                outside = middle;
            }
        }
        Some(inside)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ModelParams;

    fn channel_with_threshold(snr_threshold_db: f64) -> Channel {
        Channel::new(&Params {
            model: ModelParams {
                snr_threshold_db,
                ..ModelParams::default()
            },
            ..Params::default()
        })
    }

    #[test]
    fn the_radius_search_ends_for_any_power() {
        for power_w in [1e6, 1e20, 1e300] {
            let channel = Channel::new(&Params {
                model: ModelParams {
                    ch_tx_power_w: power_w,
                    ..ModelParams::default()
                },
                ..Params::default()
            });
            let radius = channel.hover_radius_m().unwrap();
            assert!(
                radius.is_finite() && radius <= MAX_HOVER_RADIUS_M,
                "{power_w}: {radius}"
            );
        }
    }

    #[test]
    fn reference_radius_and_rates() {
        let channel = channel_with_threshold(20.0);
        let radius = channel.hover_radius_m().unwrap();
        assert!((radius - 440.5606).abs() < 1e-3, "R* = {radius}");
        assert!((channel.rate_bps(0.0) / 1e6 - 16.7738).abs() < 1e-4);
        assert!((channel.rate_bps(radius) / 1e6 - 6.6582).abs() < 1e-4);
        assert!((channel.snr_db(radius) - 20.0).abs() < 1e-6);
    }

    #[test]
    fn radius_for_other_thresholds() {
        let r10 = channel_with_threshold(10.0).hover_radius_m().unwrap();
        let r30 = channel_with_threshold(30.0).hover_radius_m().unwrap();
        assert!((r10 - 1283.47).abs() < 1e-2, "R*(10 dB) = {r10}");
        assert!((r30 - 200.56).abs() < 1e-2, "R*(30 dB) = {r30}");
    }

    #[test]
    fn unreachable_threshold_has_no_radius() {
        assert_eq!(channel_with_threshold(60.0).hover_radius_m(), None);
    }

    #[test]
    fn snr_falls_with_distance() {
        let channel = channel_with_threshold(20.0);
        let mut previous = f64::INFINITY;
        for step in 0..400 {
            let snr = channel.snr_db(step as f64 * 10.0);
            assert!(snr < previous);
            previous = snr;
        }
    }
}
