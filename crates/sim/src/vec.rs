//! `VecSim`: N independent worlds stepped on a rayon pool. Each world only ever touches its own
//! state, so results are bitwise identical whatever the thread count.
//!
//! Autoreset follows gymnasium's NEXT_STEP mode: the step after an env's episode ends resets it
//! (its action is ignored) and returns the new first observation with `info.autoreset` set.
//! The seed of env i's k-th automatic reset is derived from the seed it was last reset with
//! and k, so a batch replays exactly from `reset(seeds)`.
//!
//! Each env also records the actions of its current episode. `snapshot` returns that record
//! with the autoreset bookkeeping and `restore` rebuilds the batch from it by replaying each
//! episode from its seed: a killed training run resumes bit-identically without serialising
//! the physics world (the world is a pure function of the episode seed and its actions).

use crate::config::SimConfig;
use crate::env::{AssemblyEnv, Observation, StepResult};
use crate::error::SimError;
use crate::rng::SplitMix64;
use pead_controller::{ConfigError, Vec6};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// `Err(Interrupted)` once `stop` is set.
fn check(stop: &AtomicBool) -> Result<(), SimError> {
    if stop.load(Ordering::Relaxed) {
        Err(SimError::Interrupted)
    } else {
        Ok(())
    }
}

/// The most worker threads a `VecSim` starts: the machine's available parallelism.
pub fn max_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A batch of environments sharing one configuration.
pub struct VecSim {
    envs: Vec<AssemblyEnv>,
    autoreset: Vec<AutoresetState>,
    /// Actions of each env's current episode; `None` after `reset_with_errors` (no seed).
    history: Vec<Option<Vec<Vec6>>>,
    /// Wall time of each env's last step, s: the scheduling order of the next one.
    step_cost_s: Vec<f64>,
    /// When each env's last step ran, and on which worker (diagnostics of the pool's idle time).
    step_span: Vec<StepSpan>,
    /// Whether any reset (or restore) has happened: stepping before one is an error.
    started: bool,
    pool: rayon::ThreadPool,
    /// Set from outside (a signal handler's poll) to stop a long call between envs; every
    /// env-level unit of work is bounded by the config's work budget, so a call stops within
    /// one unit per thread.
    interrupt: Arc<AtomicBool>,
}

/// When one env's step ran within its batch call: seconds from the call's start, and the pool
/// worker that ran it. The gaps between a worker's spans, before its first and after its last are
/// the time that worker idled in the call (`throughput --vec-only` sums them).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepSpan {
    /// Index of the pool worker that stepped the env.
    pub worker: usize,
    /// Start of the env's step, s after the call began.
    pub start_s: f64,
    /// End of the env's step, s after the call began.
    pub end_s: f64,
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
        self.episode_seed()
    }

    /// Seed of the current episode: the reset seed, then one derived per automatic reset.
    fn episode_seed(&self) -> u64 {
        if self.episodes == 0 {
            self.seed
        } else {
            SplitMix64::new(self.seed ^ self.episodes.wrapping_mul(0xD1B5_4A32_D192_ED03))
                .next_u64()
        }
    }
}

/// Everything `VecSim::restore` needs to rebuild one env exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSnapshot {
    /// Seed the env was last reset with explicitly.
    pub seed: u64,
    /// Automatic resets since then.
    pub episodes: u64,
    /// Whether the episode ended on the last step (the next `step_autoreset` resets it).
    pub pending: bool,
    /// Actions applied since the current episode began (correction factors, unclipped).
    pub actions: Vec<Vec6>,
}

impl VecSim {
    /// Builds `num_envs` (≥ 1) environments and a pool of `threads` (≥ 1) worker threads,
    /// capped at [`max_threads`]: more threads than cores only add switching.
    pub fn new(config: SimConfig, num_envs: usize, threads: usize) -> Result<Self, SimError> {
        Self::with_interrupt(config, num_envs, threads, Arc::default())
    }

    /// As [`VecSim::new`], stopping with [`SimError::Interrupted`] once `interrupt` is set,
    /// during construction and in every later call.
    pub fn with_interrupt(
        config: SimConfig,
        num_envs: usize,
        threads: usize,
        interrupt: Arc<AtomicBool>,
    ) -> Result<Self, SimError> {
        for (field, n) in [("num_envs", num_envs), ("threads", threads)] {
            if n == 0 {
                return Err(ConfigError::NotPositive {
                    field: field.into(),
                    value: 0.0,
                }
                .into());
            }
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.min(max_threads()))
            .build()
            .map_err(|e| SimError::ThreadPool(e.to_string()))?;
        config.validate()?;
        let stop = &*interrupt;
        let envs = pool.install(|| {
            (0..num_envs)
                .into_par_iter()
                .map(|_| {
                    check(stop)?;
                    AssemblyEnv::new(config.clone())
                })
                .collect::<Result<Vec<_>, _>>()
        })?;
        let n = envs.len();
        Ok(Self {
            autoreset: vec![AutoresetState::default(); n],
            history: vec![Some(Vec::new()); n],
            step_cost_s: vec![0.0; n],
            step_span: vec![StepSpan::default(); n],
            started: false,
            envs,
            pool,
            interrupt,
        })
    }

    /// The flag that interrupts this batch's calls (see [`VecSim::with_interrupt`]).
    pub fn interrupt_flag(&self) -> &Arc<AtomicBool> {
        &self.interrupt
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
            *a = AutoresetState {
                seed,
                ..AutoresetState::default()
            };
        }
        self.history.iter_mut().for_each(|h| *h = Some(Vec::new()));
        self.started = true;
        let (envs, stop) = (&mut self.envs, &*self.interrupt);
        self.pool.install(|| {
            envs.par_iter_mut()
                .zip(seeds)
                .map(|(e, &s)| check(stop).map(|()| e.reset(s)))
                .collect()
        })
    }

    /// Resets env i with the given commanded-pose error `errors[i]` (mm, rad) instead of a
    /// random one: deterministic test episodes such as the paper's ±[0.2 mm, 0.5°] corners.
    pub fn reset_with_errors(&mut self, errors: &[Vec6]) -> Result<Vec<Observation>, SimError> {
        self.check_len("errors", errors.len())?;
        if let Some((env, index, &value)) = errors.iter().enumerate().find_map(|(e, row)| {
            row.iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite())
                .map(|(i, v)| (e, i, v))
        }) {
            let source = Box::new(SimError::NonFiniteAction { index, value });
            return Err(SimError::InEnv { env, source });
        }
        self.history.iter_mut().for_each(|h| *h = None);
        self.autoreset.iter_mut().for_each(|a| a.pending = false);
        self.started = true;
        let (envs, stop) = (&mut self.envs, &*self.interrupt);
        self.pool.install(|| {
            envs.par_iter_mut()
                .zip(errors)
                .map(|(e, err)| check(stop).map(|()| e.reset_with_error(err)))
                .collect()
        })
    }

    /// Resets only env `i` (the batch still needs one full `reset` before stepping).
    pub fn reset_one(&mut self, i: usize, seed: u64) -> Result<Observation, SimError> {
        self.check_index(i)?;
        self.autoreset[i] = AutoresetState {
            seed,
            ..AutoresetState::default()
        };
        self.history[i] = Some(Vec::new());
        Ok(self.envs[i].reset(seed))
    }

    /// Steps every env, resetting instead those whose episode ended on the previous call
    /// (NEXT_STEP autoreset; see the module docs).
    pub fn step_autoreset(&mut self, actions: &[Vec6]) -> Result<Vec<StepResult>, SimError> {
        self.step_all(actions, true)
    }

    /// Steps every env with its action; the first failing env is named in the error.
    pub fn step(&mut self, actions: &[Vec6]) -> Result<Vec<StepResult>, SimError> {
        self.step_all(actions, false)
    }

    fn step_all(&mut self, actions: &[Vec6], autoreset: bool) -> Result<Vec<StepResult>, SimError> {
        if !self.started {
            return Err(SimError::NotReset);
        }
        self.check_len("actions", actions.len())?;
        // Longest predicted first (the last step's wall time), each worker taking the next env
        // as it frees up: the batch waits at most for one short step at its tail, where a
        // static split waits for whole envs (a wedged env costs 3x a free one). Which thread
        // steps an env never changes its result.
        let costs = &self.step_cost_s;
        let mut queue: Vec<_> = self
            .envs
            .iter_mut()
            .zip(&mut self.autoreset)
            .zip(&mut self.history)
            .zip(actions)
            .enumerate()
            .collect();
        queue.sort_by(|(a, _), (b, _)| costs[*b].total_cmp(&costs[*a]));
        let queue = Mutex::new(queue.into_iter());
        let stop = &*self.interrupt;
        let call = Instant::now();
        let per_worker = self.pool.broadcast(|ctx| {
            let mut done = Vec::new();
            loop {
                if stop.load(Ordering::Relaxed) {
                    return done;
                }
                let next = queue.lock().unwrap_or_else(|p| p.into_inner()).next();
                let Some((i, (((e, st), h), a))) = next else {
                    return done;
                };
                let t = Instant::now();
                let r = Self::step_one(e, st, h, a, autoreset);
                let cost_s = t.elapsed().as_secs_f64();
                let start_s = (t - call).as_secs_f64();
                let span = StepSpan {
                    worker: ctx.index(),
                    start_s,
                    end_s: start_s + cost_s,
                };
                done.push((i, r, cost_s, span));
            }
        });
        drop(queue);
        check(stop)?;
        let mut done: Vec<_> = per_worker.into_iter().flatten().collect();
        done.sort_by_key(|(i, ..)| *i);
        let results = done
            .into_iter()
            .map(|(i, r, cost, span)| {
                self.step_cost_s[i] = cost;
                self.step_span[i] = span;
                r
            })
            .collect();
        Self::name_failures(results)
    }

    fn step_one(
        e: &mut AssemblyEnv,
        st: &mut AutoresetState,
        h: &mut Option<Vec<Vec6>>,
        a: &Vec6,
        autoreset: bool,
    ) -> Result<StepResult, SimError> {
        if autoreset && (st.pending || e.is_done()) {
            st.pending = false;
            *h = Some(Vec::new());
            return Ok(e.autoreset(st.next_seed()));
        }
        let r = e.step(a)?;
        st.pending = r.terminated || r.truncated;
        // The record `restore` replays (none after `reset_with_errors`).
        if let Some(h) = h {
            h.push(*a);
        }
        Ok(r)
    }

    /// The state `restore` needs: per env, its autoreset bookkeeping and the actions of its
    /// current episode. Fails for an env whose episode began with `reset_with_errors`.
    pub fn snapshot(&self) -> Result<Vec<EnvSnapshot>, SimError> {
        self.autoreset
            .iter()
            .zip(&self.history)
            .enumerate()
            .map(|(env, (st, h))| match h {
                Some(actions) => Ok(EnvSnapshot {
                    seed: st.seed,
                    episodes: st.episodes,
                    pending: st.pending,
                    actions: actions.clone(),
                }),
                None => Err(SimError::InEnv {
                    env,
                    source: Box::new(SimError::NotReplayable),
                }),
            })
            .collect()
    }

    /// Rebuilds every env from `snapshot()` output by replaying its current episode from the
    /// episode's seed; returns the current observations. Afterwards stepping continues exactly
    /// as it would have from the moment of the snapshot, bit for bit.
    pub fn restore(&mut self, snapshots: &[EnvSnapshot]) -> Result<Vec<Observation>, SimError> {
        self.check_len("snapshots", snapshots.len())?;
        let (envs, stop) = (&mut self.envs, &*self.interrupt);
        let results: Vec<Result<Observation, SimError>> = self.pool.install(|| {
            envs.par_iter_mut()
                .zip(snapshots)
                .map(|(e, s)| Self::replay(e, s, stop))
                .collect()
        });
        check(stop)?;
        let obs = Self::name_failures(results)?;
        self.started = true;
        for ((st, h), s) in self
            .autoreset
            .iter_mut()
            .zip(&mut self.history)
            .zip(snapshots)
        {
            *st = AutoresetState {
                seed: s.seed,
                episodes: s.episodes,
                pending: s.pending,
            };
            *h = Some(s.actions.clone());
        }
        Ok(obs)
    }

    fn replay(
        e: &mut AssemblyEnv,
        s: &EnvSnapshot,
        stop: &AtomicBool,
    ) -> Result<Observation, SimError> {
        let seed = AutoresetState {
            seed: s.seed,
            episodes: s.episodes,
            pending: false,
        }
        .episode_seed();
        let mut obs = e.reset(seed);
        let mismatch = |step| SimError::ReplayMismatch {
            step,
            recorded: s.actions.len(),
        };
        for (k, a) in s.actions.iter().enumerate() {
            check(stop)?;
            if e.is_done() {
                return Err(mismatch(k));
            }
            obs = e.step(a)?.obs;
        }
        if e.is_done() != s.pending {
            return Err(mismatch(s.actions.len()));
        }
        Ok(obs)
    }

    fn name_failures<T>(results: Vec<Result<T, SimError>>) -> Result<Vec<T>, SimError> {
        results
            .into_iter()
            .enumerate()
            .map(|(env, r)| {
                r.map_err(|e| SimError::InEnv {
                    env,
                    source: Box::new(e),
                })
            })
            .collect()
    }

    /// Wall time of each env's last step (or autoreset), s: the costs that order the next
    /// step's queue. Their sum over a step against the step's wall time × threads is the pool's
    /// utilisation (`throughput --vec-only` prints it).
    pub fn last_step_costs_s(&self) -> &[f64] {
        &self.step_cost_s
    }

    /// When and on which worker each env's last step (or autoreset) ran.
    pub fn last_step_spans(&self) -> &[StepSpan] {
        &self.step_span
    }

    /// The environments (read-only).
    pub fn envs(&self) -> &[AssemblyEnv] {
        &self.envs
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), SimError> {
        if got == self.envs.len() {
            Ok(())
        } else {
            Err(SimError::Shape {
                what,
                expected: self.envs.len(),
                got,
            })
        }
    }

    fn check_index(&self, i: usize) -> Result<(), SimError> {
        if i < self.envs.len() {
            Ok(())
        } else {
            Err(SimError::Shape {
                what: "env index",
                expected: self.envs.len(),
                got: i,
            })
        }
    }
}
