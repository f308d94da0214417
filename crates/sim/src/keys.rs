//! Every configuration field by its dotted name (`"physics.friction"`), so bindings and files
//! can read and set a `SimConfig` without knowing its Rust layout. Unknown names and values of
//! the wrong kind are errors naming the field.

use crate::config::SimConfig;
use pead_controller::{ConfigError, Vec6};

/// A configuration value: a number, a list of numbers, or a list of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigValue {
    /// One number (integers are numbers too).
    Number(f64),
    /// A list of numbers (e.g. `compliance.k_hat`).
    List(Vec<f64>),
    /// A list of (x, y) points in mm (`geometry.peg_positions_mm`).
    Points(Vec<[f64; 2]>),
}

fn number(key: &str, v: &ConfigValue) -> Result<f64, ConfigError> {
    match v {
        ConfigValue::Number(x) => Ok(*x),
        _ => Err(ConfigError::Type {
            field: key.into(),
            expected: "a number",
        }),
    }
}

fn count<T: TryFrom<u64>>(key: &str, v: &ConfigValue) -> Result<T, ConfigError> {
    let x = number(key, v)?;
    let bad = || ConfigError::Type {
        field: key.into(),
        expected: "a non-negative integer",
    };
    if !(x.is_finite() && x >= 0.0 && x.fract() == 0.0) {
        return Err(bad());
    }
    T::try_from(x as u64).map_err(|_| bad())
}

fn vec6(key: &str, v: &ConfigValue) -> Result<Vec6, ConfigError> {
    match v {
        ConfigValue::List(xs) if xs.len() == 6 => Ok(std::array::from_fn(|i| xs[i])),
        ConfigValue::List(xs) => Err(ConfigError::Shape {
            field: key.into(),
            expected: 6,
            got: xs.len(),
        }),
        _ => Err(ConfigError::Type {
            field: key.into(),
            expected: "6 numbers",
        }),
    }
}

fn points(key: &str, v: &ConfigValue) -> Result<Vec<[f64; 2]>, ConfigError> {
    match v {
        ConfigValue::Points(p) => Ok(p.clone()),
        // An empty list carries no shape; validation then reports the empty peg list.
        ConfigValue::List(xs) if xs.is_empty() => Ok(vec![]),
        _ => Err(ConfigError::Type {
            field: key.into(),
            expected: "a list of (x, y) pairs",
        }),
    }
}

macro_rules! config_keys {
    ($($key:literal => $($field:ident).+ : $conv:ident as $wrap:ident),* $(,)?) => {
        /// Every settable field, in declaration order.
        pub const CONFIG_KEYS: &[&str] = &[$($key),*];

        impl SimConfig {
            /// Sets one field by dotted name. Validation of the whole config is separate
            /// (`validate`), so several fields can be set in any order first.
            pub fn set(&mut self, key: &str, value: &ConfigValue) -> Result<(), ConfigError> {
                match key {
                    $($key => self.$($field).+ = $conv(key, value)?,)*
                    _ => return Err(ConfigError::Unknown { field: key.into() }),
                }
                Ok(())
            }

            /// Reads one field by dotted name.
            pub fn get(&self, key: &str) -> Result<ConfigValue, ConfigError> {
                match key {
                    $($key => Ok($wrap(&self.$($field).+)),)*
                    _ => Err(ConfigError::Unknown { field: key.into() }),
                }
            }
        }
    };
}

fn w_num(x: &f64) -> ConfigValue {
    ConfigValue::Number(*x)
}
fn w_u32(x: &u32) -> ConfigValue {
    ConfigValue::Number(*x as f64)
}
fn w_usize(x: &usize) -> ConfigValue {
    ConfigValue::Number(*x as f64)
}
fn w_vec6(x: &Vec6) -> ConfigValue {
    ConfigValue::List(x.to_vec())
}
fn w_points(x: &[[f64; 2]]) -> ConfigValue {
    ConfigValue::Points(x.to_vec())
}

config_keys! {
    "geometry.peg_positions_mm" => geometry.peg_positions_mm: points as w_points,
    "geometry.peg_side_mm" => geometry.peg_side_mm: number as w_num,
    "geometry.peg_length_mm" => geometry.peg_length_mm: number as w_num,
    "geometry.hole_side_mm" => geometry.hole_side_mm: number as w_num,
    "geometry.hole_depth_mm" => geometry.hole_depth_mm: number as w_num,
    "geometry.chamfer_mm" => geometry.chamfer_mm: number as w_num,
    "geometry.block_margin_mm" => geometry.block_margin_mm: number as w_num,
    "geometry.floor_thickness_mm" => geometry.floor_thickness_mm: number as w_num,
    "geometry.peg_density_kg_m3" => geometry.peg_density_kg_m3: number as w_num,
    "geometry.holder_mass_kg" => geometry.holder_mass_kg: number as w_num,
    "physics.dt_s" => physics.dt_s: number as w_num,
    "physics.solver_iterations" => physics.solver_iterations: count as w_usize,
    "physics.pgs_iterations" => physics.pgs_iterations: count as w_usize,
    "physics.control_period_s" => physics.control_period_s: number as w_num,
    "physics.friction" => physics.friction: number as w_num,
    "physics.contact_frequency_hz" => physics.contact_frequency_hz: number as w_num,
    "physics.contact_damping_ratio" => physics.contact_damping_ratio: number as w_num,
    "physics.prediction_distance_mm" => physics.prediction_distance_mm: number as w_num,
    "physics.soft_ccd_mm" => physics.soft_ccd_mm: number as w_num,
    "physics.solver_contact_gap_mm" => physics.solver_contact_gap_mm: number as w_num,
    "physics.penetration_bound_um" => physics.penetration_bound_um: number as w_num,
    "physics.allowed_linear_error_mm" => physics.allowed_linear_error_mm: number as w_num,
    "physics.coupling_linear_stiffness_n_per_m" => physics.coupling_linear_stiffness_n_per_m: number as w_num,
    "physics.coupling_angular_stiffness_nm_per_rad" => physics.coupling_angular_stiffness_nm_per_rad: number as w_num,
    "physics.coupling_damping_ratio" => physics.coupling_damping_ratio: number as w_num,
    "physics.gravity_m_s2" => physics.gravity_m_s2: number as w_num,
    "init.position_error_mm" => init.position_error_mm: number as w_num,
    "init.rotation_error_rad" => init.rotation_error_rad: number as w_num,
    "init.initial_depth_mm" => init.initial_depth_mm: number as w_num,
    "init.approach_s" => init.approach_s: number as w_num,
    "compliance.k_hat" => compliance.k_hat: vec6 as w_vec6,
    "compliance.direction" => compliance.direction: vec6 as w_vec6,
    "compliance.f_ref" => compliance.f_ref: vec6 as w_vec6,
    "compliance.action_lb" => compliance.action_lb: number as w_num,
    "compliance.action_ub" => compliance.action_ub: number as w_num,
    "planner.target_depth_mm" => planner.target_depth_mm: number as w_num,
    "planner.target_steps" => planner.target_steps: count as w_u32,
    "reward.h_z" => reward.h_z: number as w_num,
    "reward.h_f" => reward.h_f: number as w_num,
    "reward.h_m" => reward.h_m: number as w_num,
    "reward.success_reward" => reward.success_reward: number as w_num,
    "reward.overload_reward" => reward.overload_reward: number as w_num,
    "episode.max_steps" => episode.max_steps: count as w_u32,
    "episode.success_tolerance_mm" => episode.success_tolerance_mm: number as w_num,
    "episode.force_limit_n" => episode.force_limit_n: number as w_num,
    "episode.moment_limit_nm" => episode.moment_limit_nm: number as w_num,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_round_trips_through_get_and_set() {
        let hard = SimConfig::hard();
        let mut c = SimConfig::paper();
        for key in CONFIG_KEYS {
            c.set(key, &hard.get(key).unwrap()).unwrap();
        }
        assert_eq!(c, hard);
    }

    #[test]
    fn unknown_keys_and_wrong_kinds_name_the_field() {
        let mut c = SimConfig::paper();
        let e = c
            .set("physics.frcition", &ConfigValue::Number(0.1))
            .unwrap_err();
        assert!(
            e.to_string().contains("unknown field `physics.frcition`"),
            "{e}"
        );
        let e = c
            .set("compliance.k_hat", &ConfigValue::List(vec![1.0; 5]))
            .unwrap_err();
        assert!(
            e.to_string().contains("compliance.k_hat") && e.to_string().contains('5'),
            "{e}"
        );
        let e = c
            .set("episode.max_steps", &ConfigValue::Number(2.5))
            .unwrap_err();
        assert!(e.to_string().contains("episode.max_steps"), "{e}");
        let e = c
            .set("physics.friction", &ConfigValue::List(vec![]))
            .unwrap_err();
        assert!(e.to_string().contains("a number"), "{e}");
    }

    #[test]
    fn the_key_list_covers_every_field() {
        // A field added to a config struct but not here would silently be unsettable: the
        // Debug output of the config has one `name: value` per field.
        let dbg = format!("{:?}", SimConfig::paper());
        let fields = dbg.matches(": ").count();
        let structs = [
            "geometry",
            "physics",
            "init",
            "compliance",
            "planner",
            "reward",
            "episode",
        ];
        assert_eq!(fields - structs.len(), CONFIG_KEYS.len(), "{dbg}");
    }
}
