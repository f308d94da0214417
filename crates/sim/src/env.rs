//! One simulated assembly episode at a time: a world of one cell (`cell.rs` says how a cell
//! resets and steps; `world.rs` how cells share a world). A `VecSim` cell and an `AssemblyEnv`
//! give bit-identical episodes for the same seed and actions.

use crate::cell::{Cell, Order, sampled_error};
use crate::config::SimConfig;
use crate::error::SimError;
use crate::rapier::prelude::*;
use crate::scene::SceneInfo;
use crate::world::SharedWorld;
use pead_controller::{EpisodeStats, Vec6};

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

/// One assembly environment.
pub struct AssemblyEnv {
    shared: SharedWorld,
}

impl AssemblyEnv {
    /// Validates the config, builds and settles the world.
    pub fn new(config: SimConfig) -> Result<Self, SimError> {
        Ok(Self {
            shared: SharedWorld::new(config, 1)?,
        })
    }

    fn cell(&self) -> &Cell {
        &self.shared.cells()[0]
    }

    /// The period's result for the one cell (`None` only for a hold, never ordered here).
    fn period(&mut self, order: Order) -> Option<Result<StepResult, SimError>> {
        self.shared.control_step(&[order]).pop().flatten()
    }

    /// Samples the initial pose error uniformly in ±`init` ranges from `seed` and resets.
    pub fn reset(&mut self, seed: u64) -> Observation {
        self.autoreset(seed).obs
    }

    /// Resets with a given commanded-pose error [x, y, z (mm), rx, ry, rz (rad, rotation vector)];
    /// the sensor model's noise stream is seeded with 0.
    pub fn reset_with_error(&mut self, error: &Vec6) -> Observation {
        self.start(*error, 0).obs
    }

    fn start(&mut self, error: Vec6, seed: u64) -> StepResult {
        match self.period(Order::Reset { error, seed }) {
            Some(Ok(r)) => r,
            // A reset is never refused.
            _ => StepResult {
                obs: self.observation(),
                reward: 0.0,
                terminated: false,
                truncated: false,
                info: StepInfo::default(),
            },
        }
    }

    /// Advances one control step with the 6-D correction factors `action` (eq. 2), clipped to
    /// [lb, ub]. Errors on non-finite actions and on stepping a finished episode.
    pub fn step(&mut self, action: &Vec6) -> Result<StepResult, SimError> {
        self.period(Order::Act(*action))
            .unwrap_or(Err(SimError::EpisodeOver))
    }

    /// Resets with `seed` and wraps the first observation as the result of an autoreset step:
    /// zero reward, not done, `info.autoreset` set.
    pub fn autoreset(&mut self, seed: u64) -> StepResult {
        let error = sampled_error(self.config(), seed);
        self.start(error, seed)
    }

    /// Advances the world one physics step (`physics.dt_s`) with the end effector's current
    /// kinematic target, through the solver-contact filter. Tests and benchmarks that drive the
    /// world by hand use this rather than `world_mut().step()`, so they see the same physics.
    pub fn physics_step(&mut self) {
        self.shared.physics_step();
    }

    /// The current state (eq. 1).
    pub fn observation(&self) -> Observation {
        self.cell().observation()
    }

    /// Actual pose of the peg group's sensor point relative to the hole frame: x, y, z in mm,
    /// rotation vector in rad (the commanded pose is in the observation).
    pub fn peg_pose(&self) -> Vec6 {
        self.cell().peg_pose(self.world())
    }

    /// Insertion depth of the peg group's sensor point below its tips-at-top pose, mm.
    pub fn peg_depth_mm(&self) -> f64 {
        self.cell().peg_depth_mm(self.world())
    }

    /// Every peg/block contact point after the last physics step (predicted ones included), in
    /// the world frame. Their impulses, summed as forces and moments about the sensor point,
    /// balance the tared sensor wrench in quasi-static contact (`tests/physics/contact.rs`).
    pub fn contacts(&self) -> Vec<Contact> {
        self.cell().contacts(self.world())
    }

    /// Deepest current peg/block overlap, m (from the narrow phase's contact distances).
    pub fn max_penetration_m(&self) -> f64 {
        self.cell().max_penetration_m(self.world())
    }

    /// Episode statistics so far.
    pub fn stats(&self) -> &EpisodeStats {
        self.cell().stats()
    }

    /// The last sensor reading (the model's output, tared), N and N·m.
    pub fn wrench(&self) -> Vec6 {
        self.cell().wrench()
    }

    /// The coupling's actual tared wrench at the last sample, N and N·m: what an ideal sensor
    /// would read.
    pub fn true_wrench(&self) -> Vec6 {
        self.cell().true_wrench()
    }

    /// The commanded-pose error the current episode started with.
    pub fn initial_error(&self) -> Vec6 {
        self.cell().initial_error()
    }

    /// Whether the current episode has ended.
    pub fn is_done(&self) -> bool {
        self.cell().is_done()
    }

    /// The configuration this env was built with.
    pub fn config(&self) -> &SimConfig {
        self.shared.config()
    }

    /// Read access to the Rapier world (diagnostics and tests).
    pub fn world(&self) -> &PhysicsWorld {
        self.shared.world()
    }

    /// Mutable access to the Rapier world (physics tests drive it directly).
    pub fn world_mut(&mut self) -> &mut PhysicsWorld {
        self.shared.world_mut()
    }

    /// Handles and constants of the scene (they change at every reset, which re-inserts the
    /// cell's bodies).
    pub fn scene(&self) -> &SceneInfo {
        self.cell().scene()
    }

    /// Pose of the sensor point with the pegs aligned and their tips at the block's top face.
    pub fn hole_frame(&self) -> Pose {
        self.cell().hole_frame()
    }
}
