//! The wrist coupling outside the contact solver: two experiments of issue 23, both off by
//! default and both failing the bounds (docs/physics.md § Speed, "Round 2").
//!
//! By default the coupling is six force-based motor rows of a free `GenericJoint`, solved in every
//! PGS pass with the contacts. With either feature the joint keeps its motor data (stiffness,
//! damping, frames) but no motor axis, so Rapier builds no row for it, and this module applies the
//! spring-damper to the peg group, integrated implicitly over an interval h:
//!
//!   λ = −h·K·(e + h·ė⁺) − h·C·ė⁺,   ė⁺ = ė_pred + A·λ,   A = J·M⁻¹·Jᵀ
//!
//! (λ: the six impulses along the flange axes at the compliance centre, J: the anchor Jacobian of
//! the peg body). Solved alone this is the free-body implicit step, whose statics are wrong under
//! contact: the body it predicts drifts toward rest during h, so a peg held by a wall sees only
//! M/(M + hC + h²K) of k·e (¼ at 1 ms; the round-2 probe). Here ė_pred carries the last
//! interval's velocity change from everything but the spring (contacts, gravity, user loads): held
//! still, the prediction is rest, so λ = −h·K·e exactly and the statics are those of the PGS motor
//! rows. The contacts' reaction to the spring lags one interval.
//!
//! - `wrist-outside-solver`: once per physics step (h = 1 ms), as an external wrench. The sensor
//!   reads −λ / substeps from the motor impulses (`sensor::raw_wrench`).
//! - `wrist-substep`: at every substep (h = 0.2 ms) inside Rapier's solver, through the vendored
//!   `PhysicsHooks::substep` (`SubstepSpring`), with J and the factorised I + D·A built at the
//!   step's first substep and reused. The sensor reads the last substep's −λ, as it reads the last
//!   substep's motor impulse by default.

use crate::rapier::prelude::*;
use crate::scene::{SceneInfo, from_real, real, to_f64, vector};

/// Whether this build applies the coupling outside the solver.
pub const OUTSIDE_SOLVER: bool = cfg!(any(
    feature = "wrist-outside-solver",
    feature = "wrist-substep"
));

/// Whether the spring is applied at every substep inside Rapier's solver (`wrist-substep`,
/// through the vendored `PhysicsHooks::substep`) rather than once per physics step.
pub const PER_SUBSTEP: bool = cfg!(feature = "wrist-substep");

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

/// `m = P·L·U` by Gaussian elimination with partial pivoting (m is I + D·A with D ≥ 0 diagonal
/// and A = J·M⁻¹·Jᵀ positive definite, so it is never singular), kept so that one factorisation
/// serves every substep of a physics step. `solve` replays the elimination on the right-hand
/// side operation for operation, so factor-then-solve gives what eliminating both at once does.
#[derive(Debug, Clone, Copy)]
struct Lu6 {
    /// The eliminated matrix: its upper triangle is U.
    u: M6,
    /// The row swapped into place at each column.
    piv: [usize; 6],
    /// `mult[col][row]`: the multiple of row `col` taken from row `row` at column `col`.
    mult: M6,
}

impl Lu6 {
    fn new(mut m: M6) -> Self {
        let mut piv = [0; 6];
        let mut mult = [[0.0; 6]; 6];
        for col in 0..6 {
            let p = (col..6)
                .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
                .unwrap_or(col);
            piv[col] = p;
            m.swap(col, p);
            let (d, pivot_row) = (m[col][col], m[col]);
            for row in col + 1..6 {
                let f = m[row][col] / d;
                mult[col][row] = f;
                if f != 0.0 {
                    for (x, p) in m[row].iter_mut().zip(pivot_row).skip(col) {
                        *x -= f * p;
                    }
                }
            }
        }
        Self { u: m, piv, mult }
    }

    fn solve(&self, mut b: [f64; 6]) -> [f64; 6] {
        for col in 0..6 {
            b.swap(col, self.piv[col]);
            for row in col + 1..6 {
                let f = self.mult[col][row];
                if f != 0.0 {
                    b[row] -= f * b[col];
                }
            }
        }
        let mut x = [0.0; 6];
        for row in (0..6).rev() {
            let s: f64 = (row + 1..6).map(|k| self.u[row][k] * x[k]).sum();
            x[row] = (b[row] - s) / self.u[row][row];
        }
        x
    }
}

/// The two bodies of the coupling over one implicit step of length `h_s`, in f64 and the world
/// frame: the flange's sensor-point anchor, its axes and velocities, and the peg body's.
struct SpringInput {
    h_s: f64,
    k: [f64; 6],
    c: [f64; 6],
    /// Flange anchor position, m; flange rotation (frame-1 axes); anchor velocity, m/s; angular
    /// velocity, rad/s.
    a1: V3,
    r1: Rotation,
    va1: V3,
    w1: V3,
    /// Peg-body anchor position, m; rotation; centre of mass, m; (v, ω) now.
    a2: V3,
    r2: Rotation,
    com: V3,
    u: [f64; 6],
    /// Inverse mass per axis, 1/kg, and world inverse inertia, 1/(kg·m²).
    im: V3,
    iinv: [V3; 3],
}

/// What the implicit solve linearises once per physics step: the flange axes, J (the peg body's
/// (v, ω) to the anchors' relative velocity in those axes), M⁻¹Jᵀ, and the factorised
/// I + D·A with D = h(hK + C), A = J·M⁻¹·Jᵀ. Over a 1 ms step the bodies turn by µrad, so the
/// substeps reuse it; the error and velocities are read fresh at each substep.
#[derive(Debug, Clone, Copy)]
struct Linearised {
    axes: [V3; 3],
    jac: M6,
    mj: M6,
    dmp: [f64; 6],
    lu: Lu6,
}

impl Linearised {
    fn new(inp: &SpringInput) -> Self {
        let h = inp.h_s;
        let r = sub(inp.a2, inp.com);
        // Frame-1 axes as rows: R1ᵀ·v is (axis_i · v).
        let axes: [V3; 3] = [Vector::X, Vector::Y, Vector::Z].map(|e| to_f64(inp.r1 * e));
        // Linear rows axis·(v + ω × r) = axis·v + (r × axis)·ω, angular rows axis·ω.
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
            let iw = inp.iinv.map(|ir| dot(ir, w));
            let im = inp.im;
            [
                im[0] * row[0],
                im[1] * row[1],
                im[2] * row[2],
                iw[0],
                iw[1],
                iw[2],
            ]
        };
        // Columns of M⁻¹Jᵀ are M⁻¹ applied to J's rows.
        let mj: M6 = jac.map(|row| minv_jt(&row));
        let a: M6 = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..6).map(|q| jac[i][q] * mj[j][q]).sum())
        });
        let dmp: [f64; 6] = std::array::from_fn(|i| h * (h * inp.k[i] + inp.c[i]));
        let lhs: M6 = std::array::from_fn(|i| {
            std::array::from_fn(|j| f64::from(u8::from(i == j)) + dmp[i] * a[i][j])
        });
        Self {
            axes,
            jac,
            mj,
            dmp,
            lu: Lu6::new(lhs),
        }
    }

    /// The impulses along the flange axes, the generalized impulse Jᵀλ on the peg body and the
    /// velocity change it gives, for `inp`, predicting the other loads' effect from `du_other`.
    fn impulse(&self, inp: &SpringInput, du_other: [f64; 6]) -> ([f64; 6], [f64; 6], [f64; 6]) {
        let h = inp.h_s;
        let to1 = |v: V3| self.axes.map(|ax| dot(ax, v));
        let e_lin = to1(sub(inp.a2, inp.a1));
        let e_ang = to_f64((inp.r1.inverse() * inp.r2).to_scaled_axis());
        let u_pred: [f64; 6] = std::array::from_fn(|i| inp.u[i] + du_other[i]);
        let rel_lin = to1(inp.va1);
        let rel_ang = to1(inp.w1);
        let edot: [f64; 6] = std::array::from_fn(|i| {
            let ju: f64 = (0..6).map(|q| self.jac[i][q] * u_pred[q]).sum();
            ju - if i < 3 { rel_lin[i] } else { rel_ang[i - 3] }
        });
        let e = [e_lin[0], e_lin[1], e_lin[2], e_ang[0], e_ang[1], e_ang[2]];
        let rhs: [f64; 6] = std::array::from_fn(|i| -h * inp.k[i] * e[i] - self.dmp[i] * edot[i]);
        let lambda = self.lu.solve(rhs);
        let p: [f64; 6] = std::array::from_fn(|q| (0..6).map(|i| self.jac[i][q] * lambda[i]).sum());
        let du: [f64; 6] = std::array::from_fn(|q| (0..6).map(|i| self.mj[i][q] * lambda[i]).sum());
        (lambda, p, du)
    }
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The joint's per-axis stiffness and damping, N/m or N·m/rad and N·s/m or N·m·s/rad.
fn gains(joint: &GenericJoint) -> ([f64; 6], [f64; 6]) {
    (
        std::array::from_fn(|i| from_real(joint.motors[i].stiffness)),
        std::array::from_fn(|i| from_real(joint.motors[i].damping)),
    )
}

impl WristSpring {
    /// The other loads' velocity change over the last interval (the spring's own taken out),
    /// from `u` now; gravity alone over `h_s` before the first.
    fn du_other(&self, u: [f64; 6], g: V3, h_s: f64) -> [f64; 6] {
        match self.prev_u {
            Some(p) => std::array::from_fn(|i| u[i] - p[i] - self.prev_du_spring[i]),
            None => [g[0] * h_s, g[1] * h_s, g[2] * h_s, 0.0, 0.0, 0.0],
        }
    }

    /// Adds this step's spring wrench to the peg body (call right before the Rapier step, with the
    /// flange's next kinematic pose already set); returns the user load to restore afterwards.
    /// Only with `wrist-outside-solver` (`wrist-substep` applies it inside the solver instead).
    pub fn apply(&mut self, world: &mut PhysicsWorld, info: &SceneInfo) -> Option<SavedLoad> {
        if !OUTSIDE_SOLVER || PER_SUBSTEP {
            return None;
        }
        let (k, c) = gains(&world.impulse_joints.get(info.joint)?.data);
        let ip = &world.integration_parameters;
        let h = from_real(ip.dt);
        let g = to_f64(world.gravity);
        let anchor = vector(0.0, 0.0, -info.compliance_centre_m);

        let ee = &world.bodies[info.ee];
        let (x1, x1_next) = (*ee.position(), *ee.next_position());
        let a1 = to_f64((x1 * Pose::from_translation(anchor)).translation);
        let a1_next = to_f64((x1_next * Pose::from_translation(anchor)).translation);
        let pegs = &world.bodies[info.pegs];
        let x2 = *pegs.position();
        let (v2, w2) = (to_f64(pegs.linvel()), to_f64(pegs.angvel()));
        let im = 1.0 / from_real(pegs.mass());
        let ii = pegs.mass_properties().effective_world_inv_inertia;
        let inp = SpringInput {
            h_s: h,
            k,
            c,
            a1,
            r1: x1.rotation,
            va1: sub(a1_next, a1).map(|v| v / h),
            w1: to_f64((x1_next.rotation * x1.rotation.inverse()).to_scaled_axis()).map(|v| v / h),
            a2: to_f64((x2 * Pose::from_translation(anchor)).translation),
            r2: x2.rotation,
            com: to_f64(pegs.center_of_mass()),
            u: [v2[0], v2[1], v2[2], w2[0], w2[1], w2[2]],
            im: [im; 3],
            iinv: [
                [ii.m11, ii.m12, ii.m13],
                [ii.m12, ii.m22, ii.m23],
                [ii.m13, ii.m23, ii.m33],
            ]
            .map(|r| r.map(from_real)),
        };
        // The body's velocity at the step's end without the spring: now, plus what contacts,
        // gravity and user loads did over the previous step.
        let (lambda, p, du_spring) =
            Linearised::new(&inp).impulse(&inp, self.du_other(inp.u, g, h));
        self.prev_u = Some(inp.u);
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

/// One cell's coupling as the substep hook applies it (`wrist-substep`).
#[cfg_attr(not(feature = "wrist-substep"), allow(dead_code))]
#[derive(Debug, Clone, Copy)]
pub struct SubstepSpring {
    ee: RigidBodyHandle,
    pegs: RigidBodyHandle,
    anchor: Vector,
    k: [f64; 6],
    c: [f64; 6],
    g: V3,
    /// The lagged state, carried from substep to substep and step to step.
    pub state: WristSpring,
    /// The last substep's impulses along the flange axes (what the sensor reads).
    pub lambda: [f64; 6],
    /// This step's linearisation, from its first substep.
    lin: Option<Linearised>,
}

impl SubstepSpring {
    /// The cell's spring for the next physics step, from its lagged state.
    pub fn new(world: &PhysicsWorld, info: &SceneInfo, state: WristSpring) -> Self {
        let (k, c) = world
            .impulse_joints
            .get(info.joint)
            .map_or(([0.0; 6], [0.0; 6]), |j| gains(&j.data));
        Self {
            ee: info.ee,
            pegs: info.pegs,
            anchor: vector(0.0, 0.0, -info.compliance_centre_m),
            k,
            c,
            g: to_f64(world.gravity),
            state,
            lambda: [0.0; 6],
            lin: None,
        }
    }

    /// One substep: the implicit spring impulse over the substep, added to the peg body.
    #[cfg(feature = "wrist-substep")]
    pub fn substep(&mut self, ctx: &mut crate::rapier::dynamics::SubstepContext) {
        let h = from_real(ctx.dt);
        let (Some(x1), Some((com1, _)), Some((v1, w1))) = (
            ctx.position(self.ee),
            ctx.center_of_mass(self.ee),
            ctx.velocity(self.ee),
        ) else {
            return;
        };
        let (Some(x2), Some((com2, _)), Some((v2, w2)), Some((im, ii))) = (
            ctx.position(self.pegs),
            ctx.center_of_mass(self.pegs),
            ctx.velocity(self.pegs),
            ctx.inv_mass_and_inertia(self.pegs),
        ) else {
            return;
        };
        let a1 = (x1 * Pose::from_translation(self.anchor)).translation;
        let (v2, w2) = (to_f64(v2), to_f64(w2));
        let inp = SpringInput {
            h_s: h,
            k: self.k,
            c: self.c,
            a1: to_f64(a1),
            r1: x1.rotation,
            va1: to_f64(v1 + w1.cross(a1 - com1)),
            w1: to_f64(w1),
            a2: to_f64((x2 * Pose::from_translation(self.anchor)).translation),
            r2: x2.rotation,
            com: to_f64(com2),
            u: [v2[0], v2[1], v2[2], w2[0], w2[1], w2[2]],
            im: to_f64(im),
            iinv: ii.map(|r| r.map(from_real)),
        };
        let du_other = self.state.du_other(inp.u, self.g, h);
        // A spring is built afresh for every physics step, so the first substep linearises.
        let lin = self.lin.get_or_insert_with(|| Linearised::new(&inp));
        let (lambda, _, du) = lin.impulse(&inp, du_other);
        self.state.prev_u = Some(inp.u);
        self.state.prev_du_spring = du;
        self.lambda = lambda;
        ctx.add_velocity(
            self.pegs,
            vector(du[0], du[1], du[2]),
            vector(du[3], du[4], du[5]),
        );
    }

    /// Writes the last substep's impulses into the joint's motors, flange side, where the sensor
    /// reads them.
    pub fn write_impulses(&self, world: &mut PhysicsWorld, info: &SceneInfo) {
        if let Some(j) = world.impulse_joints.get_mut(info.joint, false) {
            for (m, l) in j.data.motors.iter_mut().zip(self.lambda) {
                m.impulse = real(-l);
            }
        }
    }
}
