//! The six-axis force/torque sensor: the coupling wrench between robot flange and peg group.
//!
//! Convention (pead-wide): the sensor reports the wrench that the held peg group exerts on the
//! robot flange, in the sensor (end-effector) frame, moments about the sensor point, N and N·m.
//! A peg pushed −x by a hole wall reads Fx < 0; hanging pegs read Fz = −m·g before taring.

use crate::rapier::prelude::*;
use crate::scene::{SceneInfo, from_real, real, vector};
use pead_controller::Vec6;

/// Raw (untared) sensor wrench after the last physics step, N and N·m.
///
/// The coupling is a free `GenericJoint` whose six force-based motors are the spring. Each
/// motor's `impulse` is the last substep's impulse along the end-effector axes, with the sign of
/// the impulse on body 1 (the flange), so force = impulse / substep_dt (measured: hanging pegs
/// give −m·g, see `crates/sim/tests/physics/sensor.rs`).
pub fn raw_wrench(world: &PhysicsWorld, info: &SceneInfo) -> Vec6 {
    let joint = world
        .impulse_joints
        .get(info.joint)
        .expect("coupling joint exists for the world's lifetime");
    let ip = &world.integration_parameters;
    let inv_substep = ip.num_solver_iterations as f64 / from_real(ip.dt);
    let mut w = [0.0; 6];
    for (i, m) in joint.data.motors.iter().enumerate() {
        w[i] = from_real(m.impulse) * inv_substep;
    }
    // The motors act at the compliance centre c = (0, 0, −d) in the flange frame; about the
    // sensor point the moment gains c × F = (d·Fy, −d·Fx, 0). Skipped at d = 0 so the presets
    // with the spring at the sensor point read exactly what they always read.
    let d = info.compliance_centre_m;
    if d != 0.0 {
        w[3] += d * w[1];
        w[4] -= d * w[0];
    }
    w
}

/// The static wrench gravity puts on the sensor at the current flange orientation, N and N·m:
/// what a gravity-compensated sensor subtracts.
pub fn gravity_wrench(world: &PhysicsWorld, info: &SceneInfo) -> Vec6 {
    let ee = &world.bodies[info.ee];
    let rot = *ee.rotation();
    let weight_world = world.gravity * real(info.mass_kg);
    // The pegs hang on the flange: the flange carries their weight, applied at their COM.
    let f = rot.inverse() * weight_world;
    let [cx, cy, cz] = info.local_com_m;
    let m = vector(cx, cy, cz).cross(f);
    [f.x, f.y, f.z, m.x, m.y, m.z].map(from_real)
}

/// Gravity-tared sensor wrench, N and N·m.
pub fn tared_wrench(world: &PhysicsWorld, info: &SceneInfo) -> Vec6 {
    let raw = raw_wrench(world, info);
    let g = gravity_wrench(world, info);
    std::array::from_fn(|i| raw[i] - g[i])
}
