//! One cell of a world: a hole block, a peg group and the robot flange that holds it, and the
//! episode that drives them. Several cells can share one Rapier world (`world::SharedWorld`),
//! each colliding only with itself; a cell never reads another cell's bodies.
//!
//! Which body carries the initial error: the robot's *commanded* pose. The pegs start aligned,
//! `init.initial_depth_mm` inside the holes, because a 0.2 mm lateral error cannot exist for a
//! peg inside a hole with 0.05 mm clearance; the erroneous command pre-loads the coupling and the
//! pegs are pushed against the walls, so "the actual pose of the robot is not the same as the set
//! value" (paper IV-C) and contact forces are detectable from the first observation.
//!
//! Within a control step the commanded pose is interpolated linearly (slerp for rotation) over
//! the physics steps: the robot moves at constant velocity, as the planner intends, instead of
//! jumping. A cell whose peg group reaches the target depth stops there (a guarded move stops on
//! arrival, so the success sample is an arrival, not an impact into the hole floor) and holds
//! that pose for the rest of the control period while the world steps on.
//!
//! A reset takes one control period too: the cell is put back to its settled state (every body,
//! collider and the joint re-inserted, so no contact history survives), the flange holds there,
//! then moves to the erroneous pose over the period's last `init.approach_s`, and the sensor is
//! tared there. An episode is then a function of its seed (or error) and its actions only, never
//! of what the cell or the other cells of its world did before.

use crate::config::SimConfig;
use crate::contact_filter::ContactFilter;
use crate::env::{Contact, Observation, StepInfo, StepResult};
use crate::error::SimError;
use crate::rapier::prelude::*;
use crate::rng::SplitMix64;
use crate::scene::{M_PER_MM, SceneInfo, from_real, real, to_f64, vector};
use crate::sensor;
use crate::sensor_model::SensorModel;
use crate::wrist::{SavedLoad, WristSpring};
use pead_controller::{
    EpisodeStats, Outcome, Vec6, compliance_step, dense_reward, judge_step, planner_output,
    sparse_reward,
};

/// The commanded-pose error of the episode seeded with `seed`: uniform in ±`init` ranges
/// [x, y, z mm, rx, ry, rz rad].
pub fn sampled_error(config: &SimConfig, seed: u64) -> Vec6 {
    let mut rng = SplitMix64::new(seed);
    let (p, r) = (
        config.init.position_error_mm,
        config.init.rotation_error_rad,
    );
    std::array::from_fn(|i| rng.symmetric() * if i < 3 { p } else { r })
}

/// What a cell does during one control period of its world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    /// Nothing: the flange stays where it is (a cell waiting for its world-mates).
    Hold,
    /// One control step with these correction factors.
    Act(Vec6),
    /// A new episode from this commanded-pose error, the sensor's noise seeded with `seed`.
    Reset {
        /// Commanded-pose error [x, y, z mm, rx, ry, rz rad].
        error: Vec6,
        /// Seed of the sensor model's noise stream.
        seed: u64,
    },
}

/// A cell as it stood after settling, which every reset puts back into its world.
#[derive(Clone)]
pub struct Settled {
    /// Block, peg group, flange: their creation order.
    bodies: [RigidBody; 3],
    /// The colliders in creation order, each with the index of its parent in `bodies`.
    colliders: Vec<(Collider, usize)>,
    joint: ImpulseJoint,
    wrist: WristSpring,
    /// The scene's constants (its handles are those of the world it settled in).
    info: SceneInfo,
}

impl Settled {
    /// The cell `info` names in `world`, as it stands.
    pub fn take(world: &PhysicsWorld, info: &SceneInfo, wrist: WristSpring) -> Self {
        let handles = [info.block, info.pegs, info.ee];
        let mut mine: Vec<(ColliderHandle, usize)> = handles
            .iter()
            .enumerate()
            .flat_map(|(k, b)| world.bodies[*b].colliders().iter().map(move |h| (*h, k)))
            .collect();
        mine.sort_by_key(|(h, _)| h.into_raw_parts().0);
        Self {
            bodies: handles.map(|h| world.bodies[h].clone()),
            colliders: mine
                .into_iter()
                .map(|(h, k)| (world.colliders[h].clone(), k))
                .collect(),
            joint: world
                .impulse_joints
                .get(info.joint)
                .expect("the cell's coupling joint")
                .clone(),
            wrist,
            info: info.clone(),
        }
    }

    /// Inserts the cell into `world`, its colliders in `groups`; returns its handles.
    pub fn insert(&self, world: &mut PhysicsWorld, groups: InteractionGroups) -> SceneInfo {
        let [block, pegs, ee] = self.bodies.clone().map(|b| world.insert_body(b));
        let parents = [block, pegs, ee];
        for (c, k) in &self.colliders {
            let mut c = c.clone();
            c.set_collision_groups(groups);
            world.insert_collider(c, Some(parents[*k]));
        }
        let joint = world.insert_impulse_joint(ee, pegs, self.joint.data);
        // The coupling's settled impulses warm-start its rows as they did after settling.
        world
            .impulse_joints
            .get_mut(joint, false)
            .expect("just inserted")
            .impulses = self.joint.impulses;
        SceneInfo {
            ee,
            pegs,
            block,
            joint,
            ..self.info.clone()
        }
    }

    /// Removes the cell `info` names from `world`: its joint, its colliders last first, its
    /// bodies last first, so that the arenas hand the same indices back to the next `insert`
    /// (the solver orders a body's contact pairs by collider index).
    pub fn remove(world: &mut PhysicsWorld, info: &SceneInfo) {
        world.remove_impulse_joint(info.joint);
        let mut colliders: Vec<ColliderHandle> = [info.block, info.pegs, info.ee]
            .iter()
            .flat_map(|b| world.bodies[*b].colliders().to_vec())
            .collect();
        colliders.sort_by_key(|h| h.into_raw_parts().0);
        for h in colliders.iter().rev() {
            world.remove_collider(*h);
        }
        for b in [info.ee, info.pegs, info.block] {
            world.remove_body(b);
        }
    }

    /// The coupling's settled lagged state (`wrist-outside-solver`).
    pub fn wrist(&self) -> WristSpring {
        self.wrist
    }
}

/// Where a cell is within its world's current control period.
#[derive(Debug, Clone, Copy)]
enum Motion {
    Hold,
    Move {
        from: Pose,
        to: Pose,
        /// The last commanded pose reached.
        reached: Pose,
        /// The last physics step's tared wrench, once the sensor model has needed it.
        last: Option<Vec6>,
    },
    Approach {
        from: Pose,
        to: Pose,
        error: Vec6,
        seed: u64,
    },
    /// The period's sample has been taken; the flange holds until the period ends.
    Concluded,
}

/// One cell's state: its handles in the world it lives in, its settled state and its episode.
pub struct Cell {
    info: SceneInfo,
    groups: InteractionGroups,
    settled: Settled,
    /// Pose of the sensor point with the pegs aligned and their tips at the block top.
    hole_frame: Pose,
    cmd: Pose,
    /// What the F/T sensor reads (the model's output): the controller, the reward and the
    /// overload check see this, as on a real cell.
    wrench: Vec6,
    /// The coupling's actual tared wrench at the last sample.
    true_wrench: Vec6,
    sensor_model: SensorModel,
    stats: EpisodeStats,
    max_pen_m: f64,
    done: bool,
    error: Vec6,
    filter: ContactFilter,
    /// The coupling's lagged state when it is applied outside the solver (`wrist`).
    wrist: WristSpring,
    motion: Motion,
    /// The current period's result, once concluded.
    result: Option<Result<StepResult, SimError>>,
}

impl Cell {
    /// The cell `info` names in `world`; its episode is over until the first reset. It takes
    /// its settled state from the world as it is, until [`Cell::settle`] takes it again.
    pub fn new(
        config: &SimConfig,
        world: &PhysicsWorld,
        info: SceneInfo,
        groups: InteractionGroups,
        hole_frame: Pose,
    ) -> Self {
        let wrench = sensor::tared_wrench(world, &info);
        let wrist = WristSpring::default();
        Self {
            cmd: *world.bodies[info.ee].position(),
            filter: ContactFilter::new(&config.physics, info.pegs),
            settled: Settled::take(world, &info, wrist),
            wrist,
            sensor_model: SensorModel::new(&config.sensor, config.physics.dt_s),
            info,
            groups,
            hole_frame,
            wrench,
            true_wrench: wrench,
            stats: EpisodeStats::default(),
            max_pen_m: 0.0,
            done: true,
            error: [0.0; 6],
            motion: Motion::Hold,
            result: None,
        }
    }

    /// Takes the cell's state in `world` as the one every reset puts back.
    pub fn settle(&mut self, world: &PhysicsWorld) {
        self.settled = Settled::take(world, &self.info, self.wrist);
        self.cmd = *world.bodies[self.info.ee].position();
        self.wrench = sensor::tared_wrench(world, &self.info);
        self.true_wrench = self.wrench;
    }

    /// Whether the current period still moves this cell's flange (the world must step).
    pub fn is_moving(&self) -> bool {
        matches!(self.motion, Motion::Move { .. } | Motion::Approach { .. })
    }

    /// Checks `order` against the episode's state: what [`Cell::begin`] would refuse.
    pub fn check(&self, order: &Order) -> Result<(), SimError> {
        let Order::Act(action) = order else {
            return Ok(());
        };
        if self.done {
            return Err(SimError::EpisodeOver);
        }
        match action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            Some((index, &value)) => Err(SimError::NonFiniteAction { index, value }),
            None => Ok(()),
        }
    }

    /// Starts the period's `order`: plans the flange's path (or puts the cell back to its
    /// settled state, for a reset). A refused order concludes at once with its error.
    pub fn begin(&mut self, config: &SimConfig, world: &mut PhysicsWorld, order: &Order) {
        self.result = None;
        if let Err(e) = self.check(order) {
            self.result = Some(Err(e));
            self.motion = Motion::Concluded;
            return;
        }
        self.motion = match *order {
            Order::Hold => Motion::Hold,
            Order::Act(action) => {
                let pc = compliance_step(&config.compliance, &action, &self.wrench);
                let pp = planner_output(&config.planner);
                let prev = self.cmd;
                // Compliance correction in the tool frame (it acts on sensor-frame wrenches);
                // the planner moves along the hole frame's −z.
                let lin_tool = vector(pc[0], pc[1], pc[2]) * real(M_PER_MM);
                let lin_plan = vector(pp[0], pp[1], pp[2]) * real(M_PER_MM);
                let rot_tool = Rotation::from_scaled_axis(vector(pc[3], pc[4], pc[5]));
                let to = Pose::from_parts(
                    prev.translation + prev.rotation * lin_tool + lin_plan,
                    prev.rotation * rot_tool,
                );
                Motion::Move {
                    from: prev,
                    to,
                    reached: prev,
                    last: None,
                }
            }
            Order::Reset { error, seed } => {
                Settled::remove(world, &self.info);
                self.info = self.settled.insert(world, self.groups);
                self.wrist = self.settled.wrist();
                // The settled world is at rest: no velocity history to extrapolate.
                self.filter = ContactFilter::new(&config.physics, self.info.pegs);
                self.filter.record(&world.bodies);
                let from = *world.bodies[self.info.ee].position();
                let offset = Pose::from_parts(
                    vector(error[0], error[1], error[2]) * real(M_PER_MM),
                    Rotation::from_scaled_axis(vector(error[3], error[4], error[5])),
                );
                // The error is applied in the hole frame's axes, the rotation about the pivot
                // on the tool axis (`init.error_pivot_mm` below the sensor point; 0: the sensor
                // point).
                let pivot = from.translation
                    + from.rotation * vector(0.0, 0.0, -config.init.error_pivot_mm * M_PER_MM);
                let to = Pose::from_parts(
                    pivot + offset.rotation * (from.translation - pivot) + offset.translation,
                    offset.rotation * from.rotation,
                );
                self.max_pen_m = 0.0;
                Motion::Approach {
                    from,
                    to,
                    error,
                    seed,
                }
            }
        };
    }

    /// Sets the flange's target for physics step `i` (1-based) of the `n` in the period.
    pub fn drive(&mut self, config: &SimConfig, world: &mut PhysicsWorld, i: usize, n: usize) {
        let pose = match &self.motion {
            Motion::Move { from, to, .. } => from.lerp(to, real(i as f64 / n as f64)),
            Motion::Approach { from, to, .. } => {
                // Settled at the start pose until the approach, which ends with the period: the
                // first observation is the approach's last sample, as in a lone reset.
                let k = approach_steps(config).min(n);
                let moved = (i + k).saturating_sub(n);
                from.lerp(to, real(moved as f64 / k as f64))
            }
            Motion::Hold | Motion::Concluded => return,
        };
        world.bodies[self.info.ee].set_next_kinematic_position(pose);
        if let Motion::Move { reached, .. } = &mut self.motion {
            *reached = pose;
        }
    }

    /// Reads the world after physics step `i` of `n`; concludes the period on the last step or
    /// on arrival at the target depth.
    pub fn observe(&mut self, config: &SimConfig, world: &PhysicsWorld, i: usize, n: usize) {
        match &mut self.motion {
            Motion::Move { last, .. } => {
                // An ideal sensor reads the last step's wrench as is: no need to sample it
                // every step.
                if !config.sensor.is_ideal() {
                    let w = sensor::tared_wrench(world, &self.info);
                    self.sensor_model.update(&w);
                    *last = Some(w);
                }
                self.max_pen_m = self.max_pen_m.max(self.max_penetration_m(world));
                let goal_mm = config.planner.target_depth_mm - config.episode.success_tolerance_mm;
                if i == n || self.peg_depth_mm(world) >= goal_mm {
                    self.conclude_step(config, world);
                }
            }
            Motion::Approach { .. } => {
                self.max_pen_m = self.max_pen_m.max(self.max_penetration_m(world));
                if i == n {
                    self.conclude_reset(world);
                }
            }
            Motion::Hold | Motion::Concluded => {}
        }
    }

    /// The period's result: `None` for a hold, the first observation (as an autoreset step's
    /// result) for a reset.
    pub fn finish(&mut self) -> Option<Result<StepResult, SimError>> {
        self.motion = Motion::Hold;
        self.result.take()
    }

    fn conclude_step(&mut self, config: &SimConfig, world: &PhysicsWorld) {
        let Motion::Move {
            from,
            reached,
            last,
            ..
        } = self.motion
        else {
            return;
        };
        self.motion = Motion::Concluded;
        self.cmd = reached;
        let depth_mm = self.peg_depth_mm(world);
        self.true_wrench = last.unwrap_or_else(|| sensor::tared_wrench(world, &self.info));
        self.wrench = if config.sensor.is_ideal() {
            self.true_wrench
        } else {
            self.sensor_model.read()
        };
        if let Err(e) = self.check_finite(world) {
            self.result = Some(Err(e));
            return;
        }
        let dz_mm = from_real(reached.translation.z - from.translation.z) / M_PER_MM;
        let steps_taken = self.stats.steps + 1;
        let outcome = judge_step(
            &config.episode,
            &config.planner,
            depth_mm,
            &self.wrench,
            steps_taken,
        );
        let reward = dense_reward(&config.reward, dz_mm, &self.wrench)
            + sparse_reward(&config.reward, outcome);
        self.stats.record(&self.wrench, reward);
        self.done = outcome != Outcome::Running;
        self.result = Some(Ok(StepResult {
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
        }));
    }

    fn conclude_reset(&mut self, world: &PhysicsWorld) {
        let Motion::Approach {
            to, error, seed, ..
        } = self.motion
        else {
            return;
        };
        self.motion = Motion::Concluded;
        self.cmd = to;
        // The sensor is tared at the start pose: its filter and delay start settled there.
        self.true_wrench = sensor::tared_wrench(world, &self.info);
        self.sensor_model.reset(seed, &self.true_wrench);
        self.wrench = self.sensor_model.read();
        self.stats = EpisodeStats::default();
        self.done = false;
        self.error = error;
        self.result = Some(Ok(StepResult {
            obs: self.observation(),
            reward: 0.0,
            terminated: false,
            truncated: false,
            info: StepInfo {
                depth_mm: self.peg_depth_mm(world),
                max_penetration_um: self.max_pen_m * 1e6,
                autoreset: true,
                ..StepInfo::default()
            },
        }));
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
    /// rotation vector in rad.
    pub fn peg_pose(&self, world: &PhysicsWorld) -> Vec6 {
        let rel = self
            .hole_frame
            .inv_mul(world.bodies[self.info.pegs].position());
        let t = to_f64(rel.translation).map(|v| v / M_PER_MM);
        let r = to_f64(rel.rotation.to_scaled_axis());
        [t[0], t[1], t[2], r[0], r[1], r[2]]
    }

    /// Insertion depth of the peg group's sensor point below its tips-at-top pose, mm.
    pub fn peg_depth_mm(&self, world: &PhysicsWorld) -> f64 {
        let z = world.bodies[self.info.pegs].translation().z;
        from_real(self.hole_frame.translation.z - z) / M_PER_MM
    }

    /// This cell's contact pairs (every pair has a peg collider, the block's never meet).
    fn pairs<'w>(&self, world: &'w PhysicsWorld) -> impl Iterator<Item = &'w ContactPair> {
        let np = &world.narrow_phase;
        world.bodies[self.info.pegs]
            .colliders()
            .iter()
            .flat_map(move |h| np.contact_pairs_with(*h))
    }

    /// Every peg/block contact point after the last physics step (predicted ones included), in
    /// the world frame.
    pub fn contacts(&self, world: &PhysicsWorld) -> Vec<Contact> {
        let mut out = vec![];
        for pair in self.pairs(world) {
            let c1 = &world.colliders[pair.collider1];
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
    pub fn max_penetration_m(&self, world: &PhysicsWorld) -> f64 {
        let mut worst: f64 = 0.0;
        for pair in self.pairs(world) {
            for m in pair.manifolds() {
                for p in &m.points {
                    worst = worst.max(from_real(-p.dist));
                }
            }
        }
        worst
    }

    fn check_finite(&self, world: &PhysicsWorld) -> Result<(), SimError> {
        let pegs = &world.bodies[self.info.pegs];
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

    /// The contact filter, as the world's hook is to see it during the next physics step.
    pub fn filter(&self) -> &ContactFilter {
        &self.filter
    }

    /// Before a physics step: records the peg group's velocity for the filter's next step and,
    /// with `wrist-outside-solver`, applies the coupling's spring wrench (the load to put back
    /// after the step is returned).
    pub fn before_physics(&mut self, world: &mut PhysicsWorld) -> Option<SavedLoad> {
        self.filter.record(&world.bodies);
        self.wrist.apply(world, &self.info)
    }

    /// The coupling's lagged state (`wrist-outside-solver`, `wrist-substep`).
    pub fn wrist(&self) -> WristSpring {
        self.wrist
    }

    /// Takes the coupling's lagged state after a step (`wrist-substep`: the hook carried it).
    pub fn set_wrist(&mut self, wrist: WristSpring) {
        self.wrist = wrist;
    }

    /// After a physics step: puts back the load `before_physics` replaced.
    pub fn after_physics(&self, world: &mut PhysicsWorld, saved: SavedLoad) {
        WristSpring::restore(world, &self.info, saved);
    }

    /// Episode statistics so far.
    pub fn stats(&self) -> &EpisodeStats {
        &self.stats
    }

    /// The last sensor reading (the model's output, tared), N and N·m.
    pub fn wrench(&self) -> Vec6 {
        self.wrench
    }

    /// The coupling's actual tared wrench at the last sample, N and N·m.
    pub fn true_wrench(&self) -> Vec6 {
        self.true_wrench
    }

    /// The commanded-pose error the current episode started with.
    pub fn initial_error(&self) -> Vec6 {
        self.error
    }

    /// Whether the current episode has ended (or none has begun).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Handles and constants of the cell.
    pub fn scene(&self) -> &SceneInfo {
        &self.info
    }

    /// Pose of the sensor point with the pegs aligned and their tips at the block's top face.
    pub fn hole_frame(&self) -> Pose {
        self.hole_frame
    }
}

/// Physics steps of a reset's approach (at least one).
fn approach_steps(config: &SimConfig) -> usize {
    (config.init.approach_s / config.physics.dt_s)
        .round()
        .max(1.0) as usize
}
