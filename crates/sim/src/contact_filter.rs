//! Drops predicted solver contacts that cannot close within one physics step.
//!
//! With a 0.05 mm prediction distance and a 0.05 mm clearance, every wall of every hole is in
//! prediction range, so ~40 face points enter the solver at each substep although a peg
//! touches one or two walls. A point whose gap exceeds what the bodies' relative motion can
//! close in one step carries no impulse: the solver only pays for it (each manifold is its own
//! colour and SIMD bundle, because every contact shares the one dynamic peg body). Detection
//! keeps the full prediction distance, so the narrow phase and the penetration diagnostic see
//! every point; only the solver's copy is filtered, once per step.
//!
//! The reach of a point is its approach speed at the start of the step, plus any increase
//! over the last step (the speed extrapolated one step ahead), times two steps. Loaded
//! contacts sit within 1 µm (measured), so the fixed gap keeps them whatever their speed.

use crate::Real;
use crate::config::PhysicsConfig;
use crate::rapier::prelude::*;
use crate::scene::{M_PER_MM, real};

/// Safety factor on the distance the approach speed covers in one step.
pub const VELOCITY_FACTOR: f64 = 2.0;

/// A `PhysicsHooks` that keeps a solver contact only if it can close within one step.
#[derive(Debug, Clone, Copy)]
pub struct ContactFilter {
    /// Physics step, s.
    pub dt_s: Real,
    /// Gap below which a contact is always solved, m.
    pub gap_m: Real,
    /// The body whose velocity history is tracked (the peg group).
    pub body: RigidBodyHandle,
    /// That body's linear velocity at the start of the previous step, m/s.
    pub prev_linvel: Vector,
    /// That body's angular velocity at the start of the previous step, rad/s.
    pub prev_angvel: Vector,
}

impl ContactFilter {
    /// The filter for `physics.dt_s` and `physics.solver_contact_gap_mm`, tracking `body`.
    pub fn new(physics: &PhysicsConfig, body: RigidBodyHandle) -> Self {
        Self {
            dt_s: real(physics.dt_s),
            gap_m: real(physics.solver_contact_gap_mm * M_PER_MM),
            body,
            prev_linvel: Vector::ZERO,
            prev_angvel: Vector::ZERO,
        }
    }

    /// Records the tracked body's velocity before a step, for the next step's extrapolation.
    pub fn record(&mut self, bodies: &RigidBodySet) {
        let b = &bodies[self.body];
        self.prev_linvel = b.linvel();
        self.prev_angvel = b.angvel();
    }

    /// The motion of body `h` that the filter reads, looked up once per manifold; `None` for a
    /// fixed body (the block), which does not move: its points then cost no arithmetic.
    fn motion(&self, bodies: &RigidBodySet, h: Option<RigidBodyHandle>) -> Option<BodyMotion> {
        let b = h.and_then(|h| bodies.get(h)).filter(|b| !b.is_fixed())?;
        let tracked = h == Some(self.body);
        Some(BodyMotion {
            linvel: b.linvel(),
            angvel: b.angvel(),
            com: b.center_of_mass(),
            prev: tracked.then_some((self.prev_linvel, self.prev_angvel)),
        })
    }
}

/// A body's velocities and centre of mass, and for the tracked body its velocities at the start
/// of the previous step.
#[derive(Debug, Clone, Copy)]
struct BodyMotion {
    linvel: Vector,
    angvel: Vector,
    com: Vector,
    prev: Option<(Vector, Vector)>,
}

impl BodyMotion {
    /// (velocity, increase of velocity over the last step) of the material point at `p`, m/s;
    /// the same arithmetic as `RigidBody::velocity_at_point`.
    fn at(m: Option<&Self>, p: Vector) -> (Vector, Vector) {
        let Some(m) = m else {
            return (Vector::ZERO, Vector::ZERO);
        };
        let r = p - m.com;
        let v = m.linvel + m.angvel.cross(r);
        match m.prev {
            None => (v, Vector::ZERO),
            Some((lin, ang)) => (v, v - (lin + ang.cross(r))),
        }
    }
}

impl PhysicsHooks for ContactFilter {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (bodies, b1, b2) = (ctx.bodies, ctx.rigid_body1, ctx.rigid_body2);
        let Some(m) = ctx.rigid_mut() else { return };
        let n = *m.normal;
        let reach = real(VELOCITY_FACTOR) * self.dt_s;
        let (m1, m2) = (self.motion(bodies, b1), self.motion(bodies, b2));
        m.solver_contacts.retain(|c| {
            // Inside the hook the anchors are world points; the gap (p2 − p1)·n closes at
            // (v1 − v2)·n.
            let (v1, dv1) = BodyMotion::at(m1.as_ref(), c.anchor1);
            let (v2, dv2) = BodyMotion::at(m2.as_ref(), c.anchor2);
            let approach = (v1 - v2).dot(n) + (dv1 - dv2).dot(n).max(0.0);
            c.dist <= self.gap_m + reach * approach.max(0.0)
        });
    }
}
