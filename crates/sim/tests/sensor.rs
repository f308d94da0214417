//! The F/T sensor reads the coupling wrench: weight and gravity moment when hanging, zero once
//! tared, and the coupling behaves as the configured stiffness.

mod common;
use pead_sim::{SimConfig, sensor};

fn hanging() -> pead_sim::AssemblyEnv {
    let mut c = SimConfig::paper();
    // Lift the pegs well clear of the block so nothing but gravity acts.
    c.init.initial_depth_mm = 0.0;
    let mut e = common::env(c);
    let mut pose = *e.world().bodies[e.scene().ee].position();
    pose.translation.z += 0.02;
    common::move_to(&mut e, pose, 50);
    assert!(common::hold(&mut e, pose, 200) <= common::MAX_PENETRATION_M);
    e
}

#[test]
fn hanging_pegs_read_weight_and_gravity_moment_untared() {
    let e = hanging();
    let info = e.scene().clone();
    let raw = sensor::raw_wrench(e.world(), &info);
    let mg = info.mass_kg * 9.81;
    assert!((raw[2] + mg).abs() <= 0.01 * mg, "Fz {} vs −m·g {}", raw[2], -mg);
    assert!(raw[0].abs() < 1e-3 * mg && raw[1].abs() < 1e-3 * mg);
    // (COM − sensor) × (−m·g ẑ): the COM sits off the sensor in x and y.
    let c = info.local_com_m;
    let expected = [c.y * -mg, -c.x * -mg, 0.0];
    for k in 0..2 {
        assert!(
            (raw[3 + k] - expected[k]).abs() <= 0.01 * expected[k].abs(),
            "M{k} {} vs {}",
            raw[3 + k],
            expected[k]
        );
    }
    assert!(raw[5].abs() < 1e-6);
}

#[test]
fn hanging_pegs_read_zero_when_tared() {
    let e = hanging();
    let w = sensor::tared_wrench(e.world(), e.scene());
    assert!(common::norm3(&w[..3]) < 0.01, "{w:?}");
    assert!(common::norm3(&w[3..]) < 1e-4, "{w:?}");
}

/// Regression pin, not a wish: the static stiffness Rapier's force-based motors realise on a
/// free `GenericJoint`. Linear ≈ 1.05 × set; angular ≈ 0.63–0.69 × the configured value even
/// with `ANGULAR_MOTOR_SCALE` = 2 (it is not linear in the motor stiffness). docs/physics.md
/// uses these measured values for the loop-gain analysis; a Rapier upgrade that changes them
/// must update both.
#[test]
fn coupling_static_stiffness_matches_the_measured_calibration() {
    let e = hanging();
    let info = e.scene().clone();
    let w = e.world();
    let rel = w.bodies[info.ee].position().inv_mul(w.bodies[info.pegs].position());
    let p = &e.config().physics;
    let raw = sensor::raw_wrench(w, &info);
    // Linear: the sag under the weight. Angular: the tilt under the gravity moment.
    let k_lin = raw[2] / rel.translation.z / p.coupling_linear_stiffness_n_per_m;
    let r = rel.rotation.to_scaled_axis();
    let k_ang = p.coupling_angular_stiffness_nm_per_rad;
    let (kx, ky) = (raw[3] / r.x / k_ang, raw[4] / r.y / k_ang);
    assert!((k_lin - 1.053).abs() < 0.01, "linear ratio {k_lin}");
    assert!((kx - 0.630).abs() < 0.02, "angular x ratio {kx}");
    assert!((ky - 0.685).abs() < 0.02, "angular y ratio {ky}");
}
