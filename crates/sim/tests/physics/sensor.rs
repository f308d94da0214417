//! The F/T sensor reads the coupling wrench: weight and gravity moment when hanging, zero once
//! tared, and the coupling behaves as the configured stiffness.

use crate::common;
use pead_sim::rapier::prelude::*;
use pead_sim::scene::{from_real, vector};
use pead_sim::{SimConfig, sensor};

fn hanging(preset: &str) -> pead_sim::AssemblyEnv {
    let mut c = SimConfig::preset(preset).unwrap();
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
    for preset in pead_sim::PRESETS {
        hanging_reads_weight(preset);
    }
}

fn hanging_reads_weight(preset: &str) {
    let e = hanging(preset);
    let info = e.scene().clone();
    let raw = sensor::raw_wrench(e.world(), &info);
    let mg = info.mass_kg * 9.81;
    assert!(
        (raw[2] + mg).abs() <= 0.01 * mg,
        "Fz {} vs −m·g {}",
        raw[2],
        -mg
    );
    assert!(raw[0].abs() < 1e-3 * mg && raw[1].abs() < 1e-3 * mg);
    // (COM − sensor) × (−m·g ẑ): the COM sits off the sensor in x and y.
    let c = info.local_com_m;
    let expected = [c[1] * -mg, -c[0] * -mg, 0.0];
    for k in 0..2 {
        assert!(
            // 1 %, or 1e-9 N·m where the COM sits on the sensor's axis (expected 0).
            (raw[3 + k] - expected[k]).abs() <= 0.01 * expected[k].abs() + 1e-9,
            "{preset} M{k} {} vs {}",
            raw[3 + k],
            expected[k]
        );
    }
    assert!(raw[5].abs() < 1e-6);
}

#[test]
fn hanging_pegs_read_zero_when_tared() {
    let e = hanging("paper");
    let w = sensor::tared_wrench(e.world(), e.scene());
    assert!(common::norm3(&w[..3]) < 0.01, "{w:?}");
    assert!(common::norm3(&w[3..]) < 1e-4, "{w:?}");
}

/// Loads the free-floating pegs (gravity off) with a pure force at the coupling's compliance
/// centre (the sensor point unless `geometry.compliance_centre_mm` moves it) or a pure torque,
/// and returns the steady relative pose of the two bodies' anchors at that centre and the
/// sensor.
fn deflection_under(preset: &str, load_axis: usize, load: f64) -> (Pose, [f64; 6]) {
    let mut c = SimConfig::preset(preset).unwrap();
    c.physics.gravity_m_s2 = 0.0;
    c.init.initial_depth_mm = 0.0;
    let mut e = common::env(c);
    let info = e.scene().clone();
    let mut pose = *e.world().bodies[info.ee].position();
    pose.translation.z += 0.02;
    common::move_to(&mut e, pose, 50);
    let mut v = [0.0; 3];
    v[load_axis % 3] = load;
    let v = vector(v[0], v[1], v[2]);
    let body = &mut e.world_mut().bodies[info.pegs];
    let anchor = Pose::from_translation(vector(0.0, 0.0, -info.compliance_centre_m));
    if load_axis < 3 {
        let at = (*body.position() * anchor).translation;
        body.add_force_at_point(v, at, true);
    } else {
        body.add_torque(v, true);
    }
    common::hold(&mut e, pose, 1000);
    let w = e.world();
    let rel = (*w.bodies[info.ee].position() * anchor)
        .inv_mul(&(*w.bodies[info.pegs].position() * anchor));
    (rel, sensor::raw_wrench(w, &info))
}

/// The coupling is the diagonal spring the config says: each axis deflects load / k, forces do
/// not tilt the pegs, and the sensor reads the load. (With one PGS iteration per substep the
/// six motor rows stay unconverged: 5–8 % too stiff in translation and forces leak into tilts.)
#[test]
fn coupling_is_the_configured_diagonal_stiffness() {
    for preset in pead_sim::PRESETS {
        coupling_matches_its_stiffness(preset);
    }
}

fn coupling_matches_its_stiffness(preset: &str) {
    let p = SimConfig::preset(preset).unwrap().physics;
    for axis in 0..6 {
        let k = p.coupling_stiffness[axis];
        let load = if axis < 3 { 10.0 } else { 0.5 };
        let (rel, w) = deflection_under(preset, axis, load);
        let r = rel.rotation.to_scaled_axis();
        let t = rel.translation;
        let defl = [t.x, t.y, t.z, r.x, r.y, r.z].map(from_real);
        // The flange is pulled toward the load: a +load on the pegs reads +load.
        assert!(
            (w[axis] - load).abs() < 1e-3 * load,
            "axis {axis}: sensor {w:?}"
        );
        let k_eff = load / defl[axis];
        assert!(
            (k_eff / k - 1.0).abs() < 2e-3,
            "{preset} axis {axis}: k_eff {k_eff} vs {k}"
        );
        // Cross-talk: the spring load any other deflection implies is < 1 % of the applied load,
        // comparing forces and moments over the 30 mm peg length.
        const LEVER_M: f64 = 0.03;
        for (j, d) in defl.iter().enumerate() {
            if j == axis {
                continue;
            }
            let k_j = p.coupling_stiffness[j];
            let convert = match (axis < 3, j < 3) {
                (true, false) => 1.0 / LEVER_M,
                (false, true) => LEVER_M,
                _ => 1.0,
            };
            let implied = k_j * d.abs() * convert;
            assert!(
                implied < 0.01 * load,
                "{preset} axis {axis} leaks into {j}: {defl:?}"
            );
        }
    }
}
