//! The initial pose error turns about `init.error_pivot_mm` below the sensor point: on the
//! cited cell the peg tips, so a tilt does not also shift the tips 1.8 mm sideways on a 180 mm
//! tool; at 0 (the earlier presets) about the sensor point itself.

use pead_sim::{AssemblyEnv, SimConfig};

/// The commanded sensor point's x (mm) after a reset with a pure tilt `theta_rad` about y.
fn commanded_x_mm(c: SimConfig, theta_rad: f64) -> f64 {
    let mut env = AssemblyEnv::new(c).unwrap();
    env.reset_with_error(&[0.0, 0.0, 0.0, 0.0, theta_rad, 0.0])[0]
}

#[test]
fn a_tilt_about_the_tips_moves_the_sensor_point_so_the_tips_stay() {
    let theta = 0.5f64.to_radians();
    let c = SimConfig::paper();
    let d = c.init.error_pivot_mm;
    assert_eq!(d, c.geometry.tool_length_mm + c.geometry.peg_length_mm);
    let x = commanded_x_mm(c, theta);
    // Tip = sensor point + R·(0, 0, −d): its x is x − d·sin θ.
    assert!(
        (x - d * theta.sin()).abs() < 1e-9,
        "{x} vs {}",
        d * theta.sin()
    );
}

#[test]
fn a_zero_pivot_tilts_about_the_sensor_point_as_before() {
    let mut c = SimConfig::paper_edge();
    assert_eq!(c.init.error_pivot_mm, 0.0);
    c.init.error_pivot_mm = 0.0;
    assert!(commanded_x_mm(c, 0.5f64.to_radians()).abs() < 1e-12);
}
