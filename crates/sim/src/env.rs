//! One simulated assembly episode: reset from a snapshot, step the compliance-controlled robot.
//!
//! Which body carries the initial error: the robot's *commanded* pose. The pegs start aligned,
//! `init.initial_depth_mm` inside the holes, because a 0.2 mm lateral error cannot exist for a
//! peg inside a hole with 0.05 mm clearance; the erroneous command pre-loads the coupling and the
//! pegs are pushed against the walls, so "the actual pose of the robot is not the same as the set
//! value" (paper IV-C) and contact forces are detectable from the first observation.
//!
//! Within a control step the commanded pose is interpolated linearly (slerp for rotation) over
//! the physics substeps: the robot moves at constant velocity, as the planner intends, instead of
//! jumping. The step ends early when the peg group reaches the target depth (a guarded move stops
//! on arrival), so the success sample is an arrival, not an impact into the hole floor.

use crate::config::SimConfig;
use crate::contact_filter::ContactFilter;
use crate::error::SimError;
use crate::rapier::prelude::*;
use crate::rng::SplitMix64;
use crate::scene::{self, M_PER_MM, SceneInfo, from_real, real, to_f64, vector};
use crate::sensor;
use crate::sensor_model::SensorModel;
use crate::wrist::WristSpring;
use pead_controller::{
    EpisodeStats, Outcome, Vec6, compliance_step, dense_reward, judge_step, planner_output,
    sparse_reward,
};

/// The 12-D state of eq. 1: commanded robot pose relative to the hole frame (x, y, z in mm;
/// rotation vector in rad; z = −commanded insertion depth) then the tared wrench (N, N·m).
pub type Observation = [f64; 12];

/// Diagnostics of one control step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// Insertion depth of the peg group (sensor point), mm.
    pub depth_mm: f64,
    /// The episode ended in success this step.
    pub success: bool,
    /// The episode ended in overload this step.
    pub overload: bool,
    /// Largest ‖F‖ seen at control samples so far this episode, N.
    pub peak_force_n: f64,
    /// Largest ‖M‖ seen at control samples so far this episode, N·m.
    pub peak_moment_nm: f64,
    /// Deepest peg/block penetration so far this episode (reset approach included), µm.
    pub max_penetration_um: f64,
    /// Control steps taken this episode.
    pub steps: u32,
    /// This result is the reset of a `VecSim` autoreset step, not a transition: learn nothing
    /// from it (gymnasium's NEXT_STEP mode).
    pub autoreset: bool,
}

/// Result of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// Next state (eq. 1).
    pub obs: Observation,
    /// Reward r = r_d + r_s (eq. 8).
    pub reward: f64,
    /// Success or overload ended the episode.
    pub terminated: bool,
    /// The step limit ended the episode.
    pub truncated: bool,
    /// Diagnostics.
    pub info: StepInfo,
}

/// One peg/block contact point of the narrow phase after the last physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The point on the first collider of the pair, world frame (block top at z = 0, origin
    /// below the sensor point), mm.
    pub point_mm: [f64; 3],
    /// Unit normal along which the block pushes the pegs, world frame.
    pub normal: [f64; 3],
    /// Signed gap, mm: negative is penetration; a predicted contact not yet touching is > 0.
    pub dist_mm: f64,
    /// Normal impulse over the last physics step, N·s (0 for a predicted point the solver left
    /// alone); impulse / `physics.dt_s` is the force, N.
    pub impulse_n_s: f64,
}

/// Rapier state that a reset restores (all sets are `Clone`; the pipeline is only a workspace).
#[derive(Clone)]
struct Snapshot {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    islands: IslandManager,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    wrist: WristSpring,
}

impl Snapshot {
    fn take(w: &PhysicsWorld, wrist: WristSpring) -> Self {
        Self {
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            islands: w.islands.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            wrist,
        }
    }

    fn restore(&self, w: &mut PhysicsWorld, wrist: &mut WristSpring) {
        *wrist = self.wrist;
        w.bodies.clone_from(&self.bodies);
        w.colliders.clone_from(&self.colliders);
        w.broad_phase.clone_from(&self.broad_phase);
        w.narrow_phase.clone_from(&self.narrow_phase);
        w.islands.clone_from(&self.islands);
        w.impulse_joints.clone_from(&self.impulse_joints);
        w.multibody_joints.clone_from(&self.multibody_joints);
    }
}

/// Physics steps run once after building, so the snapshot holds a settled world
/// (gravity sag of the coupling, ~7 µm, already taken up).
pub const SETTLE_STEPS: usize = 100;

/// One assembly environment.
pub struct AssemblyEnv {
    config: SimConfig,
    world: PhysicsWorld,
    info: SceneInfo,
    snapshot: Snapshot,
    /// Pose of the sensor point with the pegs aligned and their tips at the block top.
    hole_frame: Pose,
    cmd: Pose,
    /// What the F/T sensor reads (the model's output): the controller, the reward and the
    /// overload check see this, as on a real cell.
    wrench: Vec6,
    /// The coupling's actual tared wrench after the last physics step.
    true_wrench: Vec6,
    sensor_model: SensorModel,
    stats: EpisodeStats,
    max_pen_m: f64,
    done: bool,
    error: Vec6,
    filter: ContactFilter,
    /// The coupling's lagged state when it is applied outside the solver (`wrist`).
    wrist: WristSpring,
}

/// Advances the world one physics step through the contact filter (and, with the
/// `wrist-outside-solver` feature, the coupling's spring wrench).
fn physics_step(
    world: &mut PhysicsWorld,
    filter: &mut ContactFilter,
    wrist: &mut WristSpring,
    info: &SceneInfo,
) {
    let before = *filter;
    filter.record(&world.bodies);
    let saved = wrist.apply(world, info);
    world.step_with_events(&before, &());
    if let Some(saved) = saved {
        WristSpring::restore(world, info, saved);
    }
}

impl AssemblyEnv {
    /// Validates the config, builds and settles the world, and takes the reset snapshot.
    pub fn new(config: SimConfig) -> Result<Self, SimError> {
        config.validate()?;
        let (mut world, info) = scene::build(&config);
        let mut filter = ContactFilter::new(&config.physics, info.pegs);
        let mut wrist = WristSpring::default();
        for _ in 0..SETTLE_STEPS {
            physics_step(&mut world, &mut filter, &mut wrist, &info);
        }
        let snapshot = Snapshot::take(&world, wrist);
        let hole_frame = scene::aligned_pose(&config.geometry, 0.0);
        let cmd = *world.bodies[info.ee].position();
        let wrench = sensor::tared_wrench(&world, &info);
        let sensor_model = SensorModel::new(&config.sensor, config.physics.dt_s);
        // Done until the first reset: stepping a never-reset env is an error.
        Ok(Self {
            config,
            world,
            info,
            snapshot,
            hole_frame,
            cmd,
            wrench,
            true_wrench: wrench,
            sensor_model,
            stats: EpisodeStats::default(),
            max_pen_m: 0.0,
            done: true,
            error: [0.0; 6],
            filter,
            wrist,
        })
    }

    /// Samples the initial pose error uniformly in ±`init` ranges from `seed` and resets.
    pub fn reset(&mut self, seed: u64) -> Observation {
        let mut rng = SplitMix64::new(seed);
        let (p, r) = (
            self.config.init.position_error_mm,
            self.config.init.rotation_error_rad,
        );
        let err: Vec6 = std::array::from_fn(|i| rng.symmetric() * if i < 3 { p } else { r });
        self.start_episode(&err, seed)
    }

    /// Resets with a given commanded-pose error [x, y, z (mm), rx, ry, rz (rad, rotation vector)];
    /// the sensor model's noise stream is seeded with 0.
    pub fn reset_with_error(&mut self, error: &Vec6) -> Observation {
        self.start_episode(error, 0)
    }

    fn start_episode(&mut self, error: &Vec6, seed: u64) -> Observation {
        self.snapshot.restore(&mut self.world, &mut self.wrist);
        // The restored world is at rest: no velocity history to extrapolate.
        self.filter.record(&self.world.bodies);
        let start = *self.world.bodies[self.info.ee].position();
        let offset = Pose::from_parts(
            vector(error[0], error[1], error[2]) * real(M_PER_MM),
            Rotation::from_scaled_axis(vector(error[3], error[4], error[5])),
        );
        // The error is applied in the hole frame's axes, the rotation about the pivot on the
        // tool axis (`init.error_pivot_mm` below the sensor point; 0: the sensor point).
        let pivot = start.translation
            + start.rotation * vector(0.0, 0.0, -self.config.init.error_pivot_mm * M_PER_MM);
        let cmd = Pose::from_parts(
            pivot + offset.rotation * (start.translation - pivot) + offset.translation,
            offset.rotation * start.rotation,
        );
        // The robot moves to the erroneous pose at constant speed, then the first observation is
        // a real sensor sample of the pre-loaded coupling.
        let n = (self.config.init.approach_s / self.config.physics.dt_s)
            .round()
            .max(1.0) as usize;
        self.max_pen_m = 0.0;
        for i in 1..=n {
            let pose = start.lerp(&cmd, real(i as f64 / n as f64));
            self.world.bodies[self.info.ee].set_next_kinematic_position(pose);
            physics_step(
                &mut self.world,
                &mut self.filter,
                &mut self.wrist,
                &self.info,
            );
            self.max_pen_m = self.max_pen_m.max(self.max_penetration_m());
        }
        self.cmd = cmd;
        // The sensor is tared at the start pose: its filter and delay start settled there.
        self.true_wrench = sensor::tared_wrench(&self.world, &self.info);
        self.sensor_model.reset(seed, &self.true_wrench);
        self.wrench = self.sensor_model.read();
        self.stats = EpisodeStats::default();
        self.done = false;
        self.error = *error;
        self.observation()
    }

    /// Advances one control step with the 6-D correction factors `action` (eq. 2), clipped to
    /// [lb, ub]. Errors on non-finite actions and on stepping a finished episode.
    pub fn step(&mut self, action: &Vec6) -> Result<StepResult, SimError> {
        if self.done {
            return Err(SimError::EpisodeOver);
        }
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::NonFiniteAction { index, value });
        }
        let c = &self.config.compliance;
        let pc = compliance_step(c, action, &self.wrench);
        let pp = planner_output(&self.config.planner);

        let prev = self.cmd;
        // Compliance correction in the tool frame (it acts on sensor-frame wrenches); the
        // planner moves along the hole frame's −z.
        let lin_tool = vector(pc[0], pc[1], pc[2]) * real(M_PER_MM);
        let lin_plan = vector(pp[0], pp[1], pp[2]) * real(M_PER_MM);
        let rot_tool = Rotation::from_scaled_axis(vector(pc[3], pc[4], pc[5]));
        let target = Pose::from_parts(
            prev.translation + prev.rotation * lin_tool + lin_plan,
            prev.rotation * rot_tool,
        );

        let n = self.config.physics.substeps_per_control();
        let goal_mm =
            self.config.planner.target_depth_mm - self.config.episode.success_tolerance_mm;
        let mut reached = prev;
        // An ideal sensor reads the last step's wrench as is: no need to sample every step.
        let sampled = !self.config.sensor.is_ideal();
        // The last physics step's tared wrench, when the sensor model already needed it.
        let mut last = None;
        for i in 1..=n {
            let pose = prev.lerp(&target, real(i as f64 / n as f64));
            self.world.bodies[self.info.ee].set_next_kinematic_position(pose);
            physics_step(
                &mut self.world,
                &mut self.filter,
                &mut self.wrist,
                &self.info,
            );
            if sampled {
                let w = sensor::tared_wrench(&self.world, &self.info);
                self.sensor_model.update(&w);
                last = Some(w);
            }
            reached = pose;
            self.max_pen_m = self.max_pen_m.max(self.max_penetration_m());
            if self.peg_depth_mm() >= goal_mm {
                break;
            }
        }
        self.cmd = reached;
        let depth_mm = self.peg_depth_mm();
        self.true_wrench = last.unwrap_or_else(|| sensor::tared_wrench(&self.world, &self.info));
        self.wrench = if sampled {
            self.sensor_model.read()
        } else {
            self.true_wrench
        };
        self.check_finite()?;

        let dz_mm = from_real(reached.translation.z - prev.translation.z) / M_PER_MM;
        let steps_taken = self.stats.steps + 1;
        let outcome = judge_step(
            &self.config.episode,
            &self.config.planner,
            depth_mm,
            &self.wrench,
            steps_taken,
        );
        let reward = dense_reward(&self.config.reward, dz_mm, &self.wrench)
            + sparse_reward(&self.config.reward, outcome);
        self.stats.record(&self.wrench, reward);
        self.done = outcome != Outcome::Running;
        Ok(StepResult {
            obs: self.observation(),
            reward,
            terminated: outcome.terminated(),
            truncated: outcome.truncated(),
            info: StepInfo {
                depth_mm,
                success: outcome == Outcome::Success,
                overload: outcome == Outcome::Overload,
                peak_force_n: self.stats.peak_force_n,
                peak_moment_nm: self.stats.peak_moment_nm,
                max_penetration_um: self.max_pen_m * 1e6,
                steps: self.stats.steps,
                autoreset: false,
            },
        })
    }

    /// Resets with `seed` and wraps the first observation as the result of an autoreset step:
    /// zero reward, not done, `info.autoreset` set.
    pub fn autoreset(&mut self, seed: u64) -> StepResult {
        let obs = self.reset(seed);
        StepResult {
            obs,
            reward: 0.0,
            terminated: false,
            truncated: false,
            info: StepInfo {
                depth_mm: self.peg_depth_mm(),
                max_penetration_um: self.max_pen_m * 1e6,
                autoreset: true,
                ..StepInfo::default()
            },
        }
    }

    /// Advances the world one physics step (`physics.dt_s`) with the end effector's current
    /// kinematic target, through the solver-contact filter. Tests and benchmarks that drive the
    /// world by hand use this rather than `world_mut().step()`, so they see the same physics.
    pub fn physics_step(&mut self) {
        physics_step(
            &mut self.world,
            &mut self.filter,
            &mut self.wrist,
            &self.info,
        );
    }

    /// The current state (eq. 1).
    pub fn observation(&self) -> Observation {
        let rel = self.hole_frame.inv_mul(&self.cmd);
        let t = to_f64(rel.translation).map(|v| v / M_PER_MM);
        let r = to_f64(rel.rotation.to_scaled_axis());
        let w = self.wrench;
        [
            t[0], t[1], t[2], r[0], r[1], r[2], w[0], w[1], w[2], w[3], w[4], w[5],
        ]
    }

    /// Actual pose of the peg group's sensor point relative to the hole frame: x, y, z in mm,
    /// rotation vector in rad (the commanded pose is in the observation).
    pub fn peg_pose(&self) -> Vec6 {
        let rel = self
            .hole_frame
            .inv_mul(self.world.bodies[self.info.pegs].position());
        let t = to_f64(rel.translation).map(|v| v / M_PER_MM);
        let r = to_f64(rel.rotation.to_scaled_axis());
        [t[0], t[1], t[2], r[0], r[1], r[2]]
    }

    /// Insertion depth of the peg group's sensor point below its tips-at-top pose, mm.
    pub fn peg_depth_mm(&self) -> f64 {
        let z = self.world.bodies[self.info.pegs].translation().z;
        from_real(self.hole_frame.translation.z - z) / M_PER_MM
    }

    /// Every peg/block contact point after the last physics step (predicted ones included), in
    /// the world frame. Their impulses, summed as forces and moments about the sensor point,
    /// balance the tared sensor wrench in quasi-static contact (`tests/contact.rs`).
    pub fn contacts(&self) -> Vec<Contact> {
        let w = &self.world;
        let mut out = vec![];
        for pair in w.narrow_phase.contact_pairs() {
            let c1 = &w.colliders[pair.collider1];
            // Rapier's manifold normal points from collider 1 to 2 and its impulses push 2.
            let sign = if c1.parent() == Some(self.info.pegs) {
                -1.0
            } else {
                1.0
            };
            for m in pair.manifolds() {
                let n = m.data.normal * sign;
                for p in &m.points {
                    let at =
                        to_f64(c1.position().transform_point(p.local_p1)).map(|v| v / M_PER_MM);
                    out.push(Contact {
                        point_mm: at,
                        normal: to_f64(n),
                        dist_mm: from_real(p.dist) / M_PER_MM,
                        impulse_n_s: from_real(p.data.impulse),
                    });
                }
            }
        }
        out
    }

    /// Deepest current peg/block overlap, m (from the narrow phase's contact distances).
    pub fn max_penetration_m(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for pair in self.world.narrow_phase.contact_pairs() {
            for m in pair.manifolds() {
                for p in &m.points {
                    worst = worst.max(from_real(-p.dist));
                }
            }
        }
        worst
    }

    fn check_finite(&self) -> Result<(), SimError> {
        let pegs = &self.world.bodies[self.info.pegs];
        let what = if !pegs.position().is_finite() {
            Some("peg pose")
        } else if !pegs.linvel().is_finite() || !pegs.angvel().is_finite() {
            Some("peg velocity")
        } else if self.wrench.iter().any(|v| !v.is_finite()) {
            Some("sensor wrench")
        } else {
            None
        };
        match what {
            Some(w) => Err(SimError::Diverged {
                step: self.stats.steps + 1,
                what: w.into(),
            }),
            None => Ok(()),
        }
    }

    /// Episode statistics so far.
    pub fn stats(&self) -> &EpisodeStats {
        &self.stats
    }

    /// The last sensor reading (the model's output, tared), N and N·m.
    pub fn wrench(&self) -> Vec6 {
        self.wrench
    }

    /// The coupling's actual tared wrench after the last physics step, N and N·m: what an
    /// ideal sensor would read.
    pub fn true_wrench(&self) -> Vec6 {
        self.true_wrench
    }

    /// The commanded-pose error the current episode started with.
    pub fn initial_error(&self) -> Vec6 {
        self.error
    }

    /// Whether the current episode has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The configuration this env was built with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// Read access to the Rapier world (diagnostics and tests).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Mutable access to the Rapier world (physics tests drive it directly).
    pub fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.world
    }

    /// Handles and constants of the scene.
    pub fn scene(&self) -> &SceneInfo {
        &self.info
    }

    /// Pose of the sensor point with the pegs aligned and their tips at the block's top face.
    pub fn hole_frame(&self) -> Pose {
        self.hole_frame
    }
}
