//! Helpers shared by the physics behaviour tests (included with `mod common;`).
#![allow(dead_code, missing_docs)]

use pead_sim::{AssemblyEnv, SimConfig};
use rapier3d_f64::prelude::*;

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
        let p = start.lerp(&pose, i as f64 / steps as f64);
        env.world_mut().bodies[ee].set_next_kinematic_position(p);
        env.physics_step();
        worst = worst.max(env.max_penetration_m());
    }
    worst
}

/// Total contact wrench the block exerts on the peg group during the last step, N and N·m,
/// moments about the sensor point, expressed in world axes.
pub fn contact_wrench_on_pegs(env: &AssemblyEnv) -> [f64; 6] {
    let w = env.world();
    let pegs = env.scene().pegs;
    let dt = w.integration_parameters.dt;
    let sensor = w.bodies[pegs].translation();
    let mut out = [0.0; 6];
    for pair in w.narrow_phase.contact_pairs() {
        let c1 = &w.colliders[pair.collider1];
        // Rapier reports pair impulses with the sign of the push on collider 2 (measured here).
        let sign = if c1.parent() == Some(pegs) { -1.0 } else { 1.0 };
        let f = pair.total_impulse() * (sign / dt);
        out[0] += f.x;
        out[1] += f.y;
        out[2] += f.z;
        // Moments from the manifold points (impulse along the normal, on collider 1's body).
        for m in pair.manifolds() {
            let n = m.data.normal;
            for p in &m.points {
                let world_p = c1.position().transform_point(p.local_p1);
                let fp = n * (p.data.impulse * sign / dt);
                let mo = (world_p - sensor).cross(fp);
                out[3] += mo.x;
                out[4] += mo.y;
                out[5] += mo.z;
            }
        }
    }
    out
}

pub fn norm3(v: &[f64]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
