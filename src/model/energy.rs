//! Propulsion and communication power of the rotary-wing UAV (paper eqs. 7-12).

use crate::params::Params;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerModel {
    blade_profile_power_w: f64,
    induced_power_w: f64,
    rotor_tip_speed_mps: f64,
    mean_induced_velocity_mps: f64,
    fuselage_drag_ratio: f64,
    air_density_kg_per_m3: f64,
    rotor_solidity: f64,
    rotor_disk_area_m2: f64,
    /// Receiver power while data flows (W).
    pub comm_power_w: f64,
}

impl PowerModel {
    pub fn new(params: &Params) -> Self {
        Self {
            blade_profile_power_w: params.model.blade_profile_power_w,
            induced_power_w: params.model.induced_power_w,
            rotor_tip_speed_mps: params.model.rotor_tip_speed_mps,
            mean_induced_velocity_mps: params.model.mean_induced_velocity_mps,
            fuselage_drag_ratio: params.model.fuselage_drag_ratio,
            air_density_kg_per_m3: params.model.air_density_kg_per_m3,
            rotor_solidity: params.model.rotor_solidity,
            rotor_disk_area_m2: params.model.rotor_disk_area_m2,
            comm_power_w: params.model.comm_power_w,
        }
    }

    /// Propulsion power P_mov(v) in level flight at speed `speed_mps` (W).
    pub(crate) fn flight_power_w(&self, speed_mps: f64) -> f64 {
        let v2 = speed_mps * speed_mps;
        let v0_2 = self.mean_induced_velocity_mps * self.mean_induced_velocity_mps;
        let blade = self.blade_profile_power_w
            * (1.0 + 3.0 * v2 / (self.rotor_tip_speed_mps * self.rotor_tip_speed_mps));
        // sqrt(1 + x^2) - x with x = v^2 / (2 v0^2) cancels catastrophically for large x;
        // 1 / (sqrt(1 + x^2) + x) is the same value, computed stably.
        let x = v2 / (2.0 * v0_2);
        let induced = self.induced_power_w * (1.0 / ((1.0 + x * x).sqrt() + x)).sqrt();
        let parasite = 0.5
            * self.fuselage_drag_ratio
            * self.air_density_kg_per_m3
            * self.rotor_solidity
            * self.rotor_disk_area_m2
            * v2
            * speed_mps;
        blade + induced + parasite
    }

    /// Propulsion power in hover, P_hov = P0 + P1 (W).
    pub(crate) fn hover_power_w(&self) -> f64 {
        self.blade_profile_power_w + self.induced_power_w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_power_is_flight_power_at_rest() {
        let model = PowerModel::new(&Params::default());
        assert!((model.flight_power_w(0.0) - model.hover_power_w()).abs() < 1e-9);
        assert!((model.hover_power_w() - 219.82).abs() < 1e-9);
    }

    #[test]
    fn flight_power_at_default_speed() {
        // P0 (1 + 3 * 225 / 14400) + P1 * ~(v0 / v) + 0.5 * 0.48 * 1.225 * 1e-4 * 0.5 * 3375.
        let model = PowerModel::new(&Params::default());
        let expected = 99.66 * (1.0 + 675.0 / 14400.0)
            + 120.16 * (0.002 / 15.0)
            + 0.5 * 0.48 * 1.225 * 1e-4 * 0.5 * 3375.0;
        assert!((model.flight_power_w(15.0) - expected).abs() < 1e-6);
    }
}
