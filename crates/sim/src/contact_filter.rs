//! Drops speculative solver contacts that cannot close within one physics step.
//!
//! With a 0.05 mm prediction distance and a 0.05 mm clearance, every wall of every hole is in
//! prediction range, so ~48 face points enter the solver at each substep although a peg
//! touches one or two walls. A point whose gap exceeds what the bodies' relative motion can
//! close in one step carries no impulse: the solver only pays for it. Detection keeps the full
//! prediction distance (the narrow phase, and so the penetration diagnostic, see every point);
//! only the solver's copy is filtered, once per step.

use crate::config::PhysicsConfig;
use crate::scene::M_PER_MM;
use rapier3d_f64::prelude::*;

/// Safety factor on the distance the approach speed covers in one step.
pub const VELOCITY_FACTOR: f64 = 2.0;

/// A `PhysicsHooks` that keeps a solver contact only if it can close within one step.
#[derive(Debug, Clone, Copy)]
pub struct ContactFilter {
    /// Physics step, s.
    pub dt_s: f64,
    /// Gap kept whatever the velocity, m.
    pub gap_m: f64,
}

impl ContactFilter {
    /// The filter for `physics.dt_s` and `physics.solver_contact_gap_mm`.
    pub fn new(physics: &PhysicsConfig) -> Self {
        Self {
            dt_s: physics.dt_s,
            gap_m: physics.solver_contact_gap_mm * M_PER_MM,
        }
    }
}

fn point_velocity(bodies: &RigidBodySet, h: Option<RigidBodyHandle>, p: Vector) -> Vector {
    match h.and_then(|h| bodies.get(h)) {
        Some(b) => b.velocity_at_point(p),
        None => Vector::ZERO,
    }
}

impl PhysicsHooks for ContactFilter {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (bodies, b1, b2) = (ctx.bodies, ctx.rigid_body1, ctx.rigid_body2);
        let Some(m) = ctx.rigid_mut() else { return };
        let n = *m.normal;
        let reach = VELOCITY_FACTOR * self.dt_s;
        m.solver_contacts.retain(|c| {
            // Inside the hook the anchors are world points; the gap (p2 − p1)·n closes at
            // (v1 − v2)·n.
            let approach = (point_velocity(bodies, b1, c.anchor1)
                - point_velocity(bodies, b2, c.anchor2))
            .dot(n);
            c.dist <= self.gap_m + reach * approach.max(0.0)
        });
    }
}
