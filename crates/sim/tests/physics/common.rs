//! Helpers shared by the physics behaviour tests (`main.rs`'s `mod common`).
#![allow(dead_code, missing_docs)]

use pead_sim::rapier::prelude::*;
use pead_sim::scene::{from_real, real, to_f64};
use pead_sim::{AssemblyEnv, SimConfig};

/// Penetration bound every physics test enforces: no tunnelling, no creeping into walls.
pub const MAX_PENETRATION_M: f64 = 10e-6;

pub fn env(config: SimConfig) -> AssemblyEnv {
    AssemblyEnv::new(config).expect("valid config")
}

/// Holds the end effector at `pose` for `steps` physics steps; returns the worst penetration.
pub fn hold(env: &mut AssemblyEnv, pose: Pose, steps: usize) -> f64 {
    let ee = env.scene().ee;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        env.world_mut().bodies[ee].set_next_kinematic_position(pose);
        env.physics_step();
        worst = worst.max(env.max_penetration_m());
    }
    worst
}

/// Moves the end effector linearly from its current pose to `pose` over `steps` physics steps.
pub fn move_to(env: &mut AssemblyEnv, pose: Pose, steps: usize) -> f64 {
    let ee = env.scene().ee;
    let start = *env.world().bodies[ee].position();
    let mut worst: f64 = 0.0;
    for i in 1..=steps {
        let p = start.lerp(&pose, real(i as f64 / steps as f64));
        env.world_mut().bodies[ee].set_next_kinematic_position(p);
        env.physics_step();
        worst = worst.max(env.max_penetration_m());
    }
    worst
}

/// Total contact wrench the block exerts on the peg group during the last step, N and N·m,
/// moments about the sensor point, expressed in world axes.
pub fn contact_wrench_on_pegs(env: &AssemblyEnv) -> [f64; 6] {
    let dt = from_real(env.world().integration_parameters.dt);
    let t = to_f64(env.world().bodies[env.scene().pegs].translation());
    let sensor_mm = [t[0] * 1e3, t[1] * 1e3, t[2] * 1e3];
    let mut out = [0.0; 6];
    for c in env.contacts() {
        let f: [f64; 3] = std::array::from_fn(|k| c.normal[k] * c.impulse_n_s / dt);
        // Lever arm in m for moments in N·m.
        let r: [f64; 3] = std::array::from_fn(|k| (c.point_mm[k] - sensor_mm[k]) * 1e-3);
        let m = [
            r[1] * f[2] - r[2] * f[1],
            r[2] * f[0] - r[0] * f[2],
            r[0] * f[1] - r[1] * f[0],
        ];
        for k in 0..3 {
            out[k] += f[k];
            out[3 + k] += m[k];
        }
    }
    out
}

pub fn norm3(v: &[f64]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
