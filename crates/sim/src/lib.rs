//! pead-sim: a Rapier simulator of the paper's three-peg asymmetric assembly task.
//!
//! A position-driven robot (kinematic end effector) holds a dynamic peg group through a six-axis
//! spring-damper that stands for robot + F/T-sensor stiffness, and inserts it into a fixed block
//! under the compliance law of `pead-controller`. Units: mm, rad, N, N·m at the API; SI inside
//! Rapier. `docs/physics.md` documents frames, signs and every contact parameter.

#[cfg(not(any(feature = "f64", feature = "f32")))]
compile_error!("pead-sim needs one of the features `f64` (the default) or `f32`");

/// Rapier's scalar (f64, or f32 with the `f32` feature). The API stays in f64 either way.
pub use rapier::math::Real;
/// The Rapier build in use: `rapier3d-f64` by default, `rapier3d` with the `f32` feature.
/// Code that touches Rapier imports `crate::rapier::prelude::*`, so it is written once.
#[cfg(feature = "f32")]
pub use rapier3d as rapier;
#[cfg(all(feature = "f64", not(feature = "f32")))]
pub use rapier3d_f64 as rapier;

pub mod cell;
pub mod config;
pub mod contact_filter;
pub mod env;
pub mod error;
pub mod keys;
pub mod rng;
pub mod scene;
pub mod sensor;
pub mod sensor_model;
pub mod validate;
pub mod vec;
pub mod world;
pub mod wrist;

pub use config::{GeometryConfig, InitConfig, PRESETS, PhysicsConfig, SimConfig};
pub use env::{AssemblyEnv, Contact, Observation, StepInfo, StepResult};
pub use error::SimError;
pub use keys::{Bound, CONFIG_KEYS, ConfigValue, FieldSpec, KeyError, Kind, SCHEMA};
pub use validate::{MAX_PEGS, MAX_WORK_PER_CALL, SLOW_WORK_PER_STEP, Work};
pub use vec::{EnvSnapshot, VecSim};
pub use world::{MAX_CELLS, SharedWorld};
