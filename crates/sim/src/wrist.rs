//! The wrist coupling outside the contact solver (cargo feature `wrist-outside-solver`, off by
//! default; an experiment of issue 23, see docs/physics.md § Speed, "Round 2").
//!
//! By default the coupling is six force-based motor rows of a free `GenericJoint`, solved in every
//! PGS pass with the contacts (~11 % of the instructions). With the feature on, the joint keeps its
//! motor data (stiffness, damping, frames) but no motor axis, so Rapier builds no row for it, and
//! this module applies the spring-damper as an external wrench on the peg group once per physics
//! step, integrated implicitly:
//!
//!   λ = −h·K·(e + h·ė⁺) − h·C·ė⁺,   ė⁺ = ė_pred + A·λ,   A = J·M⁻¹·Jᵀ
//!
//! (λ: the six impulses along the flange axes at the compliance centre, J: the anchor Jacobian of
//! the peg body, h: the physics step). Solved alone this is the free-body implicit step, whose
//! statics are wrong under contact: the body it predicts drifts toward rest during h, so a peg
//! held by a wall sees only M/(M + hC + h²K) of k·e (¼ at 1 ms; the round-2 probe). Here ė_pred
//! carries the previous step's velocity change from everything but the spring (contacts, gravity,
//! user loads): held still, the prediction is rest, so λ = −h·K·e exactly and the statics are
//! those of the PGS motor rows. The constraint impulses lag one step in the damping term only.
//!
//! The sensor reads the spring through the joint's motor impulses as before (`sensor::raw_wrench`):
//! this module writes −λ / substeps (the per-substep impulse on the flange) into them.

use crate::rapier::prelude::*;
use crate::scene::{SceneInfo, from_real, real, to_f64, vector};

/// Whether this build applies the coupling outside the solver.
pub const OUTSIDE_SOLVER: bool = cfg!(feature = "wrist-outside-solver");

type V3 = [f64; 3];
type M6 = [[f64; 6]; 6];

/// Lagged state of the implicit spring (copied with the world's snapshot).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WristSpring {
    /// The peg body's (v, ω) at the start of the previous step, world frame.
    prev_u: Option<[f64; 6]>,
    /// The velocity change the spring alone gave the peg body over the previous step.
    prev_du_spring: [f64; 6],
}

/// The user load on the peg body before the spring was added: restored bit for bit after the step.
#[derive(Debug, Clone, Copy)]
pub struct SavedLoad {
    force: Vector,
    torque: AngVector,
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Solves `m·x = b` by Gaussian elimination with partial pivoting (m is I + D·A with D ≥ 0
/// diagonal and A = J·M⁻¹·Jᵀ positive definite, so it is never singular).
fn solve6(mut m: M6, mut b: [f64; 6]) -> [f64; 6] {
    for col in 0..6 {
        let piv = (col..6)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap_or(col);
        m.swap(col, piv);
        b.swap(col, piv);
        let (d, pivot_row) = (m[col][col], m[col]);
        for row in col + 1..6 {
            let f = m[row][col] / d;
            if f != 0.0 {
                for (x, p) in m[row].iter_mut().zip(pivot_row).skip(col) {
                    *x -= f * p;
                }
                b[row] -= f * b[col];
            }
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let s: f64 = (row + 1..6).map(|k| m[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / m[row][row];
    }
    x
}

impl WristSpring {
    /// Adds this step's spring wrench to the peg body (call right before the Rapier step, with the
    /// flange's next kinematic pose already set); returns the user load to restore afterwards.
    pub fn apply(&mut self, world: &mut PhysicsWorld, info: &SceneInfo) -> Option<SavedLoad> {
        if !OUTSIDE_SOLVER {
            return None;
        }
        let joint = &world.impulse_joints.get(info.joint)?.data;
        let k: [f64; 6] = std::array::from_fn(|i| from_real(joint.motors[i].stiffness));
        let c: [f64; 6] = std::array::from_fn(|i| from_real(joint.motors[i].damping));
        let ip = &world.integration_parameters;
        let h = from_real(ip.dt);
        let g = to_f64(world.gravity);
        let anchor = vector(0.0, 0.0, -info.compliance_centre_m);

        let ee = &world.bodies[info.ee];
        let (x1, x1_next) = (*ee.position(), *ee.next_position());
        let a1 = to_f64((x1 * Pose::from_translation(anchor)).translation);
        let a1_next = to_f64((x1_next * Pose::from_translation(anchor)).translation);
        let r1 = x1.rotation;
        let w1 = to_f64((x1_next.rotation * r1.inverse()).to_scaled_axis()).map(|v| v / h);
        let va1 = sub(a1_next, a1).map(|v| v / h);

        let pegs = &world.bodies[info.pegs];
        let x2 = *pegs.position();
        let a2 = to_f64((x2 * Pose::from_translation(anchor)).translation);
        let com = to_f64(pegs.center_of_mass());
        let (v2, w2) = (to_f64(pegs.linvel()), to_f64(pegs.angvel()));
        let im = 1.0 / from_real(pegs.mass());
        let ii = pegs.mass_properties().effective_world_inv_inertia;
        let iinv = [
            [ii.m11, ii.m12, ii.m13],
            [ii.m12, ii.m22, ii.m23],
            [ii.m13, ii.m23, ii.m33],
        ]
        .map(|r| r.map(from_real));
        let r = sub(a2, com);

        // Frame-1 axes as rows: R1ᵀ·v is (axis_i · v).
        let axes: [V3; 3] = [Vector::X, Vector::Y, Vector::Z].map(|e| to_f64(r1 * e));
        let dot = |a: V3, b: V3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let to1 = |v: V3| axes.map(|ax| dot(ax, v));
        let e_lin = to1(sub(a2, a1));
        let e_ang = to_f64((r1.inverse() * x2.rotation).to_scaled_axis());

        // J maps the body's (v, ω) to the anchors' relative velocity in frame-1 axes:
        // linear rows axis·(v + ω × r) = axis·v + (r × axis)·ω, angular rows axis·ω.
        let mut jac = [[0.0; 6]; 6];
        for i in 0..3 {
            let rxa = cross(r, axes[i]);
            for j in 0..3 {
                jac[i][j] = axes[i][j];
                jac[i][3 + j] = rxa[j];
                jac[3 + i][3 + j] = axes[i][j];
            }
        }
        let minv_jt = |row: &[f64; 6]| -> [f64; 6] {
            let w = [row[3], row[4], row[5]];
            let iw = iinv.map(|ir| dot(ir, w));
            [im * row[0], im * row[1], im * row[2], iw[0], iw[1], iw[2]]
        };
        // Columns of M⁻¹Jᵀ are M⁻¹ applied to J's rows.
        let mj: [[f64; 6]; 6] = jac.map(|row| minv_jt(&row));
        let a: M6 = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..6).map(|q| jac[i][q] * mj[j][q]).sum())
        });

        // The body's velocity at the step's end without the spring: now, plus what contacts,
        // gravity and user loads did over the previous step (gravity alone on the first step).
        let u = [v2[0], v2[1], v2[2], w2[0], w2[1], w2[2]];
        let du_other: [f64; 6] = match self.prev_u {
            Some(p) => std::array::from_fn(|i| u[i] - p[i] - self.prev_du_spring[i]),
            None => [g[0] * h, g[1] * h, g[2] * h, 0.0, 0.0, 0.0],
        };
        let u_pred: [f64; 6] = std::array::from_fn(|i| u[i] + du_other[i]);
        let rel_lin = to1(va1);
        let rel_ang = to1(w1);
        let edot: [f64; 6] = std::array::from_fn(|i| {
            let ju: f64 = (0..6).map(|q| jac[i][q] * u_pred[q]).sum();
            ju - if i < 3 { rel_lin[i] } else { rel_ang[i - 3] }
        });
        let e = [e_lin[0], e_lin[1], e_lin[2], e_ang[0], e_ang[1], e_ang[2]];
        let dmp: [f64; 6] = std::array::from_fn(|i| h * (h * k[i] + c[i]));
        let lhs: M6 = std::array::from_fn(|i| {
            std::array::from_fn(|j| f64::from(u8::from(i == j)) + dmp[i] * a[i][j])
        });
        let rhs: [f64; 6] = std::array::from_fn(|i| -h * k[i] * e[i] - dmp[i] * edot[i]);
        let lambda = solve6(lhs, rhs);

        // The generalized impulse Jᵀλ on the body, and the velocity change it gives.
        let p: [f64; 6] = std::array::from_fn(|q| (0..6).map(|i| jac[i][q] * lambda[i]).sum());
        let du_spring: [f64; 6] =
            std::array::from_fn(|q| (0..6).map(|i| mj[i][q] * lambda[i]).sum());
        self.prev_u = Some(u);
        self.prev_du_spring = du_spring;

        let substeps = ip.num_solver_iterations as f64;
        if let Some(j) = world.impulse_joints.get_mut(info.joint, false) {
            for (m, l) in j.data.motors.iter_mut().zip(lambda) {
                m.impulse = real(-l / substeps);
            }
        }
        let pegs = &mut world.bodies[info.pegs];
        let saved = SavedLoad {
            force: pegs.user_force(),
            torque: pegs.user_torque(),
        };
        pegs.add_force(vector(p[0] / h, p[1] / h, p[2] / h), false);
        pegs.add_torque(vector(p[3] / h, p[4] / h, p[5] / h), false);
        Some(saved)
    }

    /// Puts the user load back as it was before `apply` (after the Rapier step).
    pub fn restore(world: &mut PhysicsWorld, info: &SceneInfo, saved: SavedLoad) {
        let pegs = &mut world.bodies[info.pegs];
        pegs.reset_forces(false);
        pegs.reset_torques(false);
        pegs.add_force(saved.force, false);
        pegs.add_torque(saved.torque, false);
    }
}
