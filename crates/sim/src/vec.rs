//! `VecSim`: N independent worlds stepped on a rayon pool. Each world only ever touches its own
//! state, so results are bitwise identical whatever the thread count.
//!
//! Autoreset follows gymnasium's NEXT_STEP mode: the step after an env's episode ends resets it
//! (its action is ignored) and returns the new first observation with `info.autoreset` set.
//! The seed of env i's k-th automatic reset is derived from the seed it was last reset with
//! and k, so a batch replays exactly from `reset(seeds)`.

use crate::config::SimConfig;
use crate::env::{AssemblyEnv, Observation, StepResult};
use crate::error::SimError;
use crate::rng::SplitMix64;
use pead_controller::Vec6;
use rayon::prelude::*;

/// A batch of environments sharing one configuration.
pub struct VecSim {
    envs: Vec<AssemblyEnv>,
    autoreset: Vec<AutoresetState>,
    pool: rayon::ThreadPool,
}

/// Per-env bookkeeping for NEXT_STEP autoreset.
#[derive(Debug, Clone, Copy, Default)]
struct AutoresetState {
    seed: u64,
    episodes: u64,
    pending: bool,
}

impl AutoresetState {
    fn next_seed(&mut self) -> u64 {
        self.episodes += 1;
        SplitMix64::new(self.seed ^ self.episodes.wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
    }
}

impl VecSim {
    /// Builds `num_envs` environments and a pool of `threads` worker threads (≥ 1).
    pub fn new(config: SimConfig, num_envs: usize, threads: usize) -> Result<Self, SimError> {
        if num_envs == 0 {
            return Err(SimError::Shape { what: "num_envs", expected: 1, got: 0 });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| SimError::ThreadPool(e.to_string()))?;
        config.validate()?;
        let envs = pool.install(|| {
            (0..num_envs)
                .into_par_iter()
                .map(|_| AssemblyEnv::new(config.clone()))
                .collect::<Result<Vec<_>, _>>()
        })?;
        Ok(Self { autoreset: vec![AutoresetState::default(); envs.len()], envs, pool })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a `VecSim` holds at least one environment.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Worker threads in the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Resets env i with `seeds[i]`.
    pub fn reset(&mut self, seeds: &[u64]) -> Result<Vec<Observation>, SimError> {
        self.check_len("seeds", seeds.len())?;
        for (a, &seed) in self.autoreset.iter_mut().zip(seeds) {
            *a = AutoresetState { seed, ..AutoresetState::default() };
        }
        let envs = &mut self.envs;
        Ok(self.pool.install(|| {
            envs.par_iter_mut().zip(seeds).map(|(e, &s)| e.reset(s)).collect()
        }))
    }

    /// Resets env i with the given commanded-pose error `errors[i]` (mm, rad) instead of a
    /// random one: deterministic test episodes such as the paper's ±[0.2 mm, 0.5°] corners.
    pub fn reset_with_errors(&mut self, errors: &[Vec6]) -> Result<Vec<Observation>, SimError> {
        self.check_len("errors", errors.len())?;
        if let Some((env, index, &value)) = errors
            .iter()
            .enumerate()
            .find_map(|(e, row)| row.iter().enumerate().find(|(_, v)| !v.is_finite()).map(|(i, v)| (e, i, v)))
        {
            let source = Box::new(SimError::NonFiniteAction { index, value });
            return Err(SimError::InEnv { env, source });
        }
        let envs = &mut self.envs;
        Ok(self.pool.install(|| {
            envs.par_iter_mut().zip(errors).map(|(e, err)| e.reset_with_error(err)).collect()
        }))
    }

    /// Resets only env `i`.
    pub fn reset_one(&mut self, i: usize, seed: u64) -> Result<Observation, SimError> {
        self.check_index(i)?;
        self.autoreset[i] = AutoresetState { seed, ..AutoresetState::default() };
        Ok(self.envs[i].reset(seed))
    }

    /// Steps every env, resetting instead those whose episode ended on the previous call
    /// (NEXT_STEP autoreset; see the module docs).
    pub fn step_autoreset(&mut self, actions: &[Vec6]) -> Result<Vec<StepResult>, SimError> {
        self.check_len("actions", actions.len())?;
        let (envs, states) = (&mut self.envs, &mut self.autoreset);
        let results: Vec<Result<StepResult, SimError>> = self.pool.install(|| {
            envs.par_iter_mut()
                .zip(states.par_iter_mut())
                .zip(actions)
                .map(|((e, st), a)| {
                    if st.pending || e.is_done() {
                        st.pending = false;
                        return Ok(e.autoreset(st.next_seed()));
                    }
                    let r = e.step(a)?;
                    st.pending = r.terminated || r.truncated;
                    Ok(r)
                })
                .collect()
        });
        Self::name_failures(results)
    }

    /// Steps every env with its action; the first failing env is named in the error.
    pub fn step(&mut self, actions: &[Vec6]) -> Result<Vec<StepResult>, SimError> {
        self.check_len("actions", actions.len())?;
        let envs = &mut self.envs;
        let results: Vec<Result<StepResult, SimError>> = self.pool.install(|| {
            envs.par_iter_mut().zip(actions).map(|(e, a)| e.step(a)).collect()
        });
        Self::name_failures(results)
    }

    fn name_failures(results: Vec<Result<StepResult, SimError>>) -> Result<Vec<StepResult>, SimError> {
        results
            .into_iter()
            .enumerate()
            .map(|(env, r)| r.map_err(|e| SimError::InEnv { env, source: Box::new(e) }))
            .collect()
    }

    /// The environments (read-only).
    pub fn envs(&self) -> &[AssemblyEnv] {
        &self.envs
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), SimError> {
        if got == self.envs.len() {
            Ok(())
        } else {
            Err(SimError::Shape { what, expected: self.envs.len(), got })
        }
    }

    fn check_index(&self, i: usize) -> Result<(), SimError> {
        if i < self.envs.len() {
            Ok(())
        } else {
            Err(SimError::Shape { what: "env index", expected: self.envs.len(), got: i })
        }
    }
}
