//! Same seed and actions give bitwise-equal trajectories: fresh env vs reused env, and a
//! `VecSim` on 1 vs 2 threads, on the `paper` plant with its noisy, filtered, delayed sensor.

use pead_sim::{AssemblyEnv, MAX_CELLS, SimConfig, VecSim};

fn actions(step: u32, env: usize) -> [f64; 6] {
    std::array::from_fn(|i| (((step as usize * 7 + env * 3 + i) % 17) as f64 / 8.0 - 1.0) * 0.8)
}

fn trajectory(e: &mut AssemblyEnv, seed: u64) -> Vec<u64> {
    env_trajectory(e, seed, 0)
}

/// Observation and reward bits of one episode (at most 30 steps) under env `env`'s actions.
fn env_trajectory(e: &mut AssemblyEnv, seed: u64, env: usize) -> Vec<u64> {
    let mut bits: Vec<u64> = e.reset(seed).iter().map(|v| v.to_bits()).collect();
    for t in 0..30 {
        let r = e.step(&actions(t, env)).expect("finite");
        bits.extend(r.obs.iter().map(|v| v.to_bits()));
        bits.push(r.reward.to_bits());
        if r.terminated || r.truncated {
            break;
        }
    }
    bits
}

#[test]
fn fresh_and_reused_envs_give_bitwise_equal_trajectories() {
    let mut fresh = AssemblyEnv::new(SimConfig::paper()).unwrap();
    let a = trajectory(&mut fresh, 42);
    let mut reused = AssemblyEnv::new(SimConfig::paper()).unwrap();
    trajectory(&mut reused, 7);
    let b = trajectory(&mut reused, 42);
    assert_eq!(a, b);
    assert_ne!(
        a,
        trajectory(&mut reused, 43),
        "different seeds must differ"
    );
}

/// Every cell of a shared world is bit for bit the same env alone: the solver colours a body's
/// pairs by collider index, and a reset leaves no history (docs/physics.md, "Several cells in one
/// world").
#[test]
fn an_env_in_a_shared_world_is_bitwise_the_same_env_alone() {
    // A full world and a one-cell world.
    let n = MAX_CELLS + 1;
    let mut sim = VecSim::new(SimConfig::paper(), n, 1).unwrap();
    assert_eq!(sim.worlds(), 2, "worlds of {MAX_CELLS} and 1 cells");
    let seeds: Vec<u64> = (200..200 + n as u64).collect();
    let mut batch: Vec<Vec<u64>> = sim
        .reset(&seeds)
        .unwrap()
        .iter()
        .map(|o| o.iter().map(|v| v.to_bits()).collect())
        .collect();
    let mut live = vec![true; n];
    for t in 0..30 {
        let acts: Vec<[f64; 6]> = (0..n).map(|i| actions(t, i)).collect();
        for (i, r) in sim.step_autoreset(&acts).unwrap().iter().enumerate() {
            if !live[i] {
                continue;
            }
            batch[i].extend(r.obs.iter().map(|v| v.to_bits()));
            batch[i].push(r.reward.to_bits());
            live[i] = !(r.terminated || r.truncated);
        }
    }
    for i in [0, 1, n - 2, n - 1] {
        let seed = seeds[i];
        let mut alone = AssemblyEnv::new(SimConfig::paper()).unwrap();
        // A reused env too: its earlier episode leaves nothing behind.
        env_trajectory(&mut alone, seed + 1000, i);
        assert_eq!(batch[i], env_trajectory(&mut alone, seed, i), "env {i}");
    }
}

fn batch(threads: usize) -> Vec<u64> {
    let n = 4;
    let mut sim = VecSim::new(SimConfig::paper(), n, threads).unwrap();
    let seeds: Vec<u64> = (100..100 + n as u64).collect();
    let mut bits: Vec<u64> = sim
        .reset(&seeds)
        .unwrap()
        .iter()
        .flatten()
        .map(|v| v.to_bits())
        .collect();
    for t in 0..20 {
        let acts: Vec<[f64; 6]> = (0..n).map(|i| actions(t, i)).collect();
        // Autoreset: the paper plant's overloads end some episodes early.
        for r in sim.step_autoreset(&acts).unwrap() {
            bits.extend(r.obs.iter().map(|v| v.to_bits()));
            bits.push(r.reward.to_bits());
        }
    }
    bits
}

#[test]
fn vecsim_is_bitwise_identical_on_one_and_two_threads() {
    assert_eq!(batch(1), batch(2));
}

#[test]
fn vecsim_reports_bad_actions_with_the_env_index() {
    let mut sim = VecSim::new(SimConfig::paper(), 2, 1).unwrap();
    sim.reset(&[0, 1]).unwrap();
    let err = sim
        .step(&[[0.0; 6], [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]])
        .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("env 1") && msg.contains("action[1]"), "{msg}");
    assert!(
        sim.step(&[[0.0; 6]])
            .unwrap_err()
            .to_string()
            .contains("expected 2")
    );
}

fn autoreset_run(threads: usize) -> (Vec<u64>, usize) {
    let n = 2;
    let mut sim = VecSim::new(SimConfig::paper(), n, threads).unwrap();
    sim.reset(&[5, 6]).unwrap();
    let mut last_done = vec![false; n];
    let mut bits = vec![];
    let mut resets = 0;
    for t in 0..120 {
        let acts: Vec<[f64; 6]> = (0..n).map(|i| actions(t, i)).collect();
        for (i, r) in sim.step_autoreset(&acts).unwrap().into_iter().enumerate() {
            // NEXT_STEP: the step after an episode ends is a reset step, and only that one.
            assert_eq!(r.info.autoreset, last_done[i], "env {i} step {t}");
            if r.info.autoreset {
                resets += 1;
                assert_eq!(r.reward, 0.0);
                assert!(!r.terminated && !r.truncated);
                assert!(
                    (r.obs[2] + 1.0).abs() <= 0.2 + 1e-9,
                    "starts 1 mm deep: z {}",
                    r.obs[2]
                );
            }
            last_done[i] = r.terminated || r.truncated;
            bits.extend(r.obs.iter().map(|v| v.to_bits()));
        }
    }
    (bits, resets)
}

#[test]
fn vecsim_autoresets_on_the_step_after_an_episode_ends_deterministically() {
    let (one, resets) = autoreset_run(1);
    assert!(
        resets >= 2,
        "120 steps hold at least two episodes per env: {resets} resets"
    );
    assert_eq!(one, autoreset_run(2).0);
}

fn step_bits(sim: &mut VecSim, t: u32) -> Vec<u64> {
    let acts: Vec<[f64; 6]> = (0..sim.len()).map(|i| actions(t, i)).collect();
    let mut bits = vec![];
    for r in sim.step_autoreset(&acts).unwrap() {
        bits.extend(r.obs.iter().map(|v| v.to_bits()));
        bits.extend([
            r.reward.to_bits(),
            r.terminated as u64,
            r.info.autoreset as u64,
        ]);
    }
    bits
}

#[test]
fn restoring_a_snapshot_continues_bit_identically_across_autoresets() {
    let mut original = VecSim::new(SimConfig::paper(), 3, 2).unwrap();
    original.reset(&[11, 12, 13]).unwrap();
    for t in 0..70 {
        step_bits(&mut original, t);
    }
    let snap = original.snapshot().unwrap();
    assert!(
        snap.iter().any(|s| s.episodes > 0),
        "70 steps cross an automatic reset"
    );
    let expected: Vec<u64> = (70..150)
        .flat_map(|t| step_bits(&mut original, t))
        .collect();

    // A fresh batch on another thread count, as after a killed process.
    let mut resumed = VecSim::new(SimConfig::paper(), 3, 1).unwrap();
    resumed.restore(&snap).unwrap();
    let got: Vec<u64> = (70..150).flat_map(|t| step_bits(&mut resumed, t)).collect();
    assert_eq!(got, expected);
}

#[test]
fn snapshot_refuses_episodes_without_a_seed_and_restore_detects_a_diverging_replay() {
    let mut sim = VecSim::new(SimConfig::paper(), 1, 1).unwrap();
    sim.reset_with_errors(&[[0.1, 0.0, 0.0, 0.0, 0.0, 0.0]])
        .unwrap();
    let err = sim.snapshot().unwrap_err().to_string();
    assert!(
        err.contains("env 0") && err.contains("reset_with_errors"),
        "{err}"
    );

    sim.reset(&[3]).unwrap();
    while !sim.step(&[[0.0; 6]]).unwrap()[0].terminated {}
    let mut snap = sim.snapshot().unwrap();
    assert!(snap[0].pending);
    snap[0].actions.push([0.0; 6]); // one action past the episode's end
    let err = sim.restore(&snap).unwrap_err().to_string();
    assert!(err.contains("replay diverged"), "{err}");
}

/// Resets enough for a leak to show: each reset used to leave ~3-10 of a body's 128 solver
/// colour bits set (its removed pairs kept them), so after ~20 resets the peg group's colours
/// saturated and its pairs fell back to the sequential solver in edge order, which depends on
/// the world's history (issue 48: a resumed run diverged from the uninterrupted one).
const LONG_HISTORY_EPISODES: u64 = 60;

#[test]
fn an_env_reset_many_times_is_bitwise_a_fresh_env() {
    let mut reused = AssemblyEnv::new(SimConfig::paper()).unwrap();
    for seed in 0..LONG_HISTORY_EPISODES {
        env_trajectory(&mut reused, 500 + seed, seed as usize);
    }
    let mut fresh = AssemblyEnv::new(SimConfig::paper()).unwrap();
    for seed in [42, 43, 44] {
        assert_eq!(
            env_trajectory(&mut reused, seed, 0),
            env_trajectory(&mut fresh, seed, 0),
            "seed {seed}"
        );
    }
}

/// Observation and reward bits of `periods` autoreset steps of a 2-env batch.
fn long_run(sim: &mut VecSim, from: u32, periods: u32) -> Vec<u64> {
    (from..from + periods)
        .flat_map(|t| step_bits(sim, t))
        .collect()
}

#[test]
fn world_mates_leave_no_trace_over_many_autoresets() {
    // One world of two cells against two worlds of one: the grouping threads choose.
    let mut shared = VecSim::new(SimConfig::paper(), 2, 1).unwrap();
    let mut apart = VecSim::new(SimConfig::paper(), 2, 2).unwrap();
    assert_eq!((shared.worlds(), apart.worlds()), (1, 2));
    shared.reset(&[5, 6]).unwrap();
    apart.reset(&[5, 6]).unwrap();
    let periods = 30 * LONG_HISTORY_EPISODES as u32;
    assert_eq!(long_run(&mut shared, 0, periods), long_run(&mut apart, 0, periods));
}

#[test]
fn a_snapshot_after_many_episodes_restores_bit_identically() {
    let mut original = VecSim::new(SimConfig::paper(), 2, 1).unwrap();
    original.reset(&[21, 22]).unwrap();
    let periods = 30 * LONG_HISTORY_EPISODES as u32;
    long_run(&mut original, 0, periods);
    let snap = original.snapshot().unwrap();
    assert!(snap.iter().all(|s| s.episodes >= 20), "{:?}", snap.iter().map(|s| s.episodes).collect::<Vec<_>>());
    let expected = long_run(&mut original, periods, 200);
    let mut resumed = VecSim::new(SimConfig::paper(), 2, 1).unwrap();
    resumed.restore(&snap).unwrap();
    assert_eq!(long_run(&mut resumed, periods, 200), expected);
}
