//! `VecSim`: N independent environments, cells of shared worlds of up to `MAX_CELLS`
//! (`world::SharedWorld`), the worlds stepped on a rayon pool. A cell's numbers do not depend on
//! its world-mates (`world.rs`), so results are bitwise identical whatever the thread count and
//! however the envs are grouped, and equal to an `AssemblyEnv`'s for the same seed and actions.
//!
//! Autoreset follows gymnasium's NEXT_STEP mode: the step after an env's episode ends resets it
//! (its action is ignored) and returns the new first observation with `info.autoreset` set; the
//! reset takes that control period, while the env's world-mates step.
//! The seed of env i's k-th automatic reset is derived from the seed it was last reset with
//! and k, so a batch replays exactly from `reset(seeds)`.
//!
//! Each env also records the actions of its current episode. `snapshot` returns that record
//! with the autoreset bookkeeping and `restore` rebuilds the batch from it by replaying each
//! episode from its seed: a killed training run resumes bit-identically without serialising
//! the physics world (the world is a pure function of the episode seed and its actions).

use crate::cell::{Cell, Order, sampled_error};
use crate::config::SimConfig;
use crate::env::{Contact, Observation, StepResult};
use crate::error::SimError;
use crate::rng::SplitMix64;
use crate::world::{MAX_CELLS, SharedWorld};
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
    /// Env i is cell `i % per_world` of world `i / per_world`.
    worlds: Vec<SharedWorld>,
    per_world: usize,
    num_envs: usize,
    autoreset: Vec<AutoresetState>,
    /// Actions of each env's current episode; `None` after `reset_with_errors` (no seed).
    history: Vec<Option<Vec<Vec6>>>,
    /// Wall time of each world's last control period, s: the scheduling order of the next one.
    step_cost_s: Vec<f64>,
    /// When each world's last period ran, and on which worker (diagnostics of the pool's idle
    /// time).
    step_span: Vec<StepSpan>,
    /// Whether any reset (or restore) has happened: stepping before one is an error.
    started: bool,
    pool: rayon::ThreadPool,
    /// Set from outside (a signal handler's poll) to stop a long call between worlds; every
    /// world-level unit of work is bounded by the config's work budget, so a call stops within
    /// one unit per thread.
    interrupt: Arc<AtomicBool>,
}

/// When one world's control period ran within its batch call: seconds from the call's start, and
/// the pool worker that ran it. The gaps between a worker's spans, before its first and after its last are
/// the time that worker idled in the call (`throughput --vec-only` sums them).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepSpan {
    /// Index of the pool worker that stepped the world.
    pub worker: usize,
    /// Start of the world's period, s after the call began.
    pub start_s: f64,
    /// End of the world's period, s after the call began.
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
        // Full worlds fill the solver's lanes; but never fewer worlds than threads, or a thread
        // idles. Which envs share a world never changes their numbers.
        let per_world = MAX_CELLS.min(num_envs.div_ceil(pool.current_num_threads()));
        let sizes: Vec<usize> = (0..num_envs.div_ceil(per_world))
            .map(|w| per_world.min(num_envs - w * per_world))
            .collect();
        let stop = &*interrupt;
        let worlds = pool.install(|| {
            sizes
                .par_iter()
                .map(|&n| {
                    check(stop)?;
                    SharedWorld::new(config.clone(), n)
                })
                .collect::<Result<Vec<_>, _>>()
        })?;
        Ok(Self {
            autoreset: vec![AutoresetState::default(); num_envs],
            history: vec![Some(Vec::new()); num_envs],
            step_cost_s: vec![0.0; worlds.len()],
            step_span: vec![StepSpan::default(); worlds.len()],
            started: false,
            worlds,
            per_world,
            num_envs,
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
        self.num_envs
    }

    /// Always false: a `VecSim` holds at least one environment.
    pub fn is_empty(&self) -> bool {
        self.num_envs == 0
    }

    /// Worker threads in the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Number of shared worlds the envs are cells of.
    pub fn worlds(&self) -> usize {
        self.worlds.len()
    }

    fn cell(&self, i: usize) -> (&SharedWorld, &Cell) {
        let w = &self.worlds[i / self.per_world];
        (w, &w.cells()[i % self.per_world])
    }

    /// Resets env i with `seeds[i]`.
    pub fn reset(&mut self, seeds: &[u64]) -> Result<Vec<Observation>, SimError> {
        self.check_len("seeds", seeds.len())?;
        let config = self.worlds[0].config();
        let orders: Vec<Order> = seeds
            .iter()
            .map(|&seed| Order::Reset {
                error: sampled_error(config, seed),
                seed,
            })
            .collect();
        let obs = self.observations(&orders)?;
        for (a, &seed) in self.autoreset.iter_mut().zip(seeds) {
            *a = AutoresetState {
                seed,
                ..AutoresetState::default()
            };
        }
        self.history.iter_mut().for_each(|h| *h = Some(Vec::new()));
        self.started = true;
        Ok(obs)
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
        let orders: Vec<Order> = errors
            .iter()
            .map(|&error| Order::Reset { error, seed: 0 })
            .collect();
        let obs = self.observations(&orders)?;
        self.history.iter_mut().for_each(|h| *h = None);
        self.autoreset.iter_mut().for_each(|a| a.pending = false);
        self.started = true;
        Ok(obs)
    }

    /// Runs reset `orders` and returns the first observations.
    fn observations(&mut self, orders: &[Order]) -> Result<Vec<Observation>, SimError> {
        let results = self.period(orders)?;
        Self::name_failures(
            results
                .into_iter()
                .map(|r| r.unwrap_or(Err(SimError::NotReset)).map(|r| r.obs))
                .collect(),
        )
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
        let resets: Vec<bool> = (0..self.num_envs)
            .map(|i| autoreset && (self.autoreset[i].pending || self.cell(i).1.is_done()))
            .collect();
        // Refused actions fail the call before anything moves.
        for (i, (a, &r)) in actions.iter().zip(&resets).enumerate() {
            if !r {
                self.cell(i)
                    .1
                    .check(&Order::Act(*a))
                    .map_err(|e| SimError::InEnv {
                        env: i,
                        source: Box::new(e),
                    })?;
            }
        }
        let (config, autoreset) = (self.worlds[0].config(), &mut self.autoreset);
        let orders: Vec<Order> = (0..self.num_envs)
            .map(|i| {
                if resets[i] {
                    let seed = autoreset[i].next_seed();
                    Order::Reset {
                        error: sampled_error(config, seed),
                        seed,
                    }
                } else {
                    Order::Act(actions[i])
                }
            })
            .collect();
        let results = self.period(&orders)?;
        let mut out = Vec::with_capacity(self.num_envs);
        for (i, r) in results.into_iter().enumerate() {
            let r = r.unwrap_or(Err(SimError::EpisodeOver));
            if resets[i] {
                self.autoreset[i].pending = false;
                self.history[i] = Some(Vec::new());
            } else if let Ok(r) = &r {
                self.autoreset[i].pending = r.terminated || r.truncated;
                // The record `restore` replays (none after `reset_with_errors`).
                if let Some(h) = &mut self.history[i] {
                    h.push(actions[i]);
                }
            }
            out.push(r);
        }
        Self::name_failures(out)
    }

    /// One control period of every world, each cell carrying out `orders[env]`: longest
    /// predicted world first (the last period's wall time), each worker taking the next world
    /// as it frees up, so the batch waits at most for one short world at its tail. Which thread
    /// steps a world never changes its result.
    fn period(
        &mut self,
        orders: &[Order],
    ) -> Result<Vec<Option<Result<StepResult, SimError>>>, SimError> {
        let costs = &self.step_cost_s;
        let mut queue: Vec<_> = self
            .worlds
            .iter_mut()
            .zip(orders.chunks(self.per_world))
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
                let Some((w, (world, orders))) = next else {
                    return done;
                };
                let t = Instant::now();
                let r = world.control_step(orders);
                let cost_s = t.elapsed().as_secs_f64();
                let start_s = (t - call).as_secs_f64();
                let span = StepSpan {
                    worker: ctx.index(),
                    start_s,
                    end_s: start_s + cost_s,
                };
                done.push((w, r, cost_s, span));
            }
        });
        drop(queue);
        check(stop)?;
        let mut done: Vec<_> = per_worker.into_iter().flatten().collect();
        done.sort_by_key(|(w, ..)| *w);
        let mut results = Vec::with_capacity(self.num_envs);
        for (w, r, cost, span) in done {
            self.step_cost_s[w] = cost;
            self.step_span[w] = span;
            results.extend(r);
        }
        Ok(results)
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
    ///
    /// The envs replay in lockstep: an env with fewer recorded actions holds until its reset
    /// is due, so that all end together (a reset leaves no history, so the hold is forgotten).
    pub fn restore(&mut self, snapshots: &[EnvSnapshot]) -> Result<Vec<Observation>, SimError> {
        self.check_len("snapshots", snapshots.len())?;
        let config = self.worlds[0].config().clone();
        let longest = snapshots.iter().map(|s| s.actions.len()).max().unwrap_or(0);
        let mut obs = vec![[0.0; 12]; self.num_envs];
        for t in 0..=longest {
            let orders: Vec<Order> = snapshots
                .iter()
                .map(|s| {
                    let start = longest - s.actions.len();
                    if t < start {
                        Order::Hold
                    } else if t == start {
                        let seed = AutoresetState {
                            seed: s.seed,
                            episodes: s.episodes,
                            pending: false,
                        }
                        .episode_seed();
                        Order::Reset {
                            error: sampled_error(&config, seed),
                            seed,
                        }
                    } else {
                        Order::Act(s.actions[t - start - 1])
                    }
                })
                .collect();
            // An episode that ends before its record does: another config or build.
            for (i, (o, s)) in orders.iter().zip(snapshots).enumerate() {
                if matches!(o, Order::Act(_)) && self.cell(i).1.is_done() {
                    let step = t - (longest - s.actions.len()) - 1;
                    return Err(SimError::InEnv {
                        env: i,
                        source: Box::new(SimError::ReplayMismatch {
                            step,
                            recorded: s.actions.len(),
                        }),
                    });
                }
            }
            let results = self.period(&orders)?;
            for (i, r) in results.into_iter().enumerate() {
                if let Some(r) = r {
                    obs[i] = r
                        .map_err(|e| SimError::InEnv {
                            env: i,
                            source: Box::new(e),
                        })?
                        .obs;
                }
            }
        }
        for (i, s) in snapshots.iter().enumerate() {
            if self.cell(i).1.is_done() != s.pending {
                return Err(SimError::InEnv {
                    env: i,
                    source: Box::new(SimError::ReplayMismatch {
                        step: s.actions.len(),
                        recorded: s.actions.len(),
                    }),
                });
            }
        }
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

    /// Wall time of each world's last control period (its cells' steps or resets), s: the
    /// costs that order the next period's queue. Their sum over a step against the step's wall
    /// time × threads is the pool's utilisation (`throughput --vec-only` prints it).
    pub fn last_step_costs_s(&self) -> &[f64] {
        &self.step_cost_s
    }

    /// When and on which worker each world's last control period ran.
    pub fn last_step_spans(&self) -> &[StepSpan] {
        &self.step_span
    }

    /// The configuration every env was built with.
    pub fn config(&self) -> &SimConfig {
        self.worlds[0].config()
    }

    /// Each env's actual peg-group pose in the hole frame: x, y, z mm, rotation vector rad.
    pub fn peg_poses(&self) -> Vec<Vec6> {
        (0..self.num_envs)
            .map(|i| {
                let (w, c) = self.cell(i);
                c.peg_pose(w.world())
            })
            .collect()
    }

    /// Env i's peg/block contact points after the last physics step (`AssemblyEnv::contacts`).
    pub fn contacts(&self, i: usize) -> Result<Vec<Contact>, SimError> {
        self.check_index(i)?;
        let (w, c) = self.cell(i);
        Ok(c.contacts(w.world()))
    }

    /// The commanded-pose error env i's current episode started with.
    pub fn initial_error(&self, i: usize) -> Result<Vec6, SimError> {
        self.check_index(i)?;
        Ok(self.cell(i).1.initial_error())
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), SimError> {
        if got == self.num_envs {
            Ok(())
        } else {
            Err(SimError::Shape {
                what,
                expected: self.num_envs,
                got,
            })
        }
    }

    fn check_index(&self, i: usize) -> Result<(), SimError> {
        if i < self.num_envs {
            Ok(())
        } else {
            Err(SimError::Shape {
                what: "env index",
                expected: self.num_envs,
                got: i,
            })
        }
    }
}
