//! Throughput of the default task: physics-step cost by contact state, whole-episode control
//! steps per second on 1 and 2 threads, reset cost, memory per env. Ends with one JSON line.
//!
//! `cargo run --release -p pead-sim --example throughput [-- --preset hard --envs 8 --episodes 4]`

use pead_sim::{AssemblyEnv, SimConfig, VecSim};

mod common;
use common::{arg, config_from_args};
use std::time::Instant;

/// Mean µs per physics step while holding the robot at a pose (free / in contact / wedged).
fn physics_step_us(config: &SimConfig, error: [f64; 6], push_mm: f64) -> (f64, f64) {
    let mut env = AssemblyEnv::new(config.clone()).expect("valid config");
    env.reset_with_error(&error);
    let info = env.scene().clone();
    let mut pose = *env.world().bodies[info.ee].position();
    pose.translation.z -= pead_sim::scene::real(push_mm * 1e-3);
    env.world_mut().bodies[info.ee].set_next_kinematic_position(pose);
    for _ in 0..50 {
        env.physics_step();
    }
    let n = 2000;
    let t = Instant::now();
    for _ in 0..n {
        env.physics_step();
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / n as f64;
    (us, env.max_penetration_m() * 1e6)
}

/// FNV-1a over the bits of every observation and reward: equal digests mean bit-identical
/// trajectories, so two builds (or CPUs) can be compared from their JSON lines.
fn fold_digest(digest: &mut u64, values: impl IntoIterator<Item = f64>) {
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            *digest = (*digest ^ b as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
}

/// Control steps/s over `episodes × envs` autoreset episodes, worst penetration, success rate,
/// and the trajectory digest.
fn episodes(
    config: &SimConfig,
    envs: usize,
    threads: usize,
    episodes: usize,
) -> (f64, f64, f64, u64) {
    let mut sim = VecSim::new(config.clone(), envs, threads).expect("valid config");
    sim.reset(&(0..envs as u64).collect::<Vec<_>>())
        .expect("seeds match");
    let actions = vec![[0.0; 6]; envs];
    let (mut steps, mut finished, mut success) = (0usize, 0usize, 0usize);
    let mut max_pen: f64 = 0.0;
    let mut digest = 0xcbf2_9ce4_8422_2325;
    let t = Instant::now();
    while finished < episodes * envs {
        for r in sim.step_autoreset(&actions).expect("finite actions") {
            fold_digest(&mut digest, r.obs.iter().copied().chain([r.reward]));
            if r.info.autoreset {
                continue;
            }
            steps += 1;
            max_pen = max_pen.max(r.info.max_penetration_um);
            if r.terminated || r.truncated {
                finished += 1;
                success += r.info.success as usize;
            }
        }
    }
    let rate = steps as f64 / t.elapsed().as_secs_f64();
    (rate, max_pen, success as f64 / finished as f64, digest)
}

/// Batch steps/s of `VecSim::step_autoreset` with zero actions: the same work as
/// `benches/vec_throughput.py` does through Python.
fn vec_only(config: &SimConfig) {
    let envs: usize = arg("--envs", "8").parse().expect("--envs is an integer");
    let threads: usize = arg("--threads", "1")
        .parse()
        .expect("--threads is an integer");
    let steps: usize = arg("--steps", "20").parse().expect("--steps is an integer");
    let mut sim = VecSim::new(config.clone(), envs, threads).expect("valid config");
    sim.reset(&(0..envs as u64).collect::<Vec<_>>())
        .expect("seeds match");
    let actions = vec![[0.0; 6]; envs];
    // Where two threads lose against two cores: `busy_s` sums each env step's own wall time
    // (measured inside the worker), `in_step_s` is the wall time inside `step_autoreset`.
    // busy / (in_step × threads) is the pool's utilisation (idle at the batch barrier and
    // hand-off); busy / (steps × envs) is the mean env step, which grows when the two cores slow
    // each other down (shared cache, memory, the host); wall − in_step is the caller's serial part.
    let threads_n = sim.threads();
    let (mut in_step_s, mut busy_s) = (0.0, 0.0);
    // The idle time split by where it falls: before a worker's first env (waking it), between its
    // envs (taking the next one), after its last (waiting at the barrier); and the barrier wait
    // that longest-first on the *actual* costs would have left (the best any order can do).
    let (mut lead_s, mut gap_s, mut tail_s, mut oracle_tail_s) = (0.0, 0.0, 0.0, 0.0);
    let t = Instant::now();
    for _ in 0..steps {
        let c = Instant::now();
        sim.step_autoreset(&actions).expect("finite actions");
        let call_s = c.elapsed().as_secs_f64();
        in_step_s += call_s;
        busy_s += sim.last_step_costs_s().iter().sum::<f64>();
        let spans = sim.last_step_spans();
        for w in 0..threads_n {
            let mut mine: Vec<_> = spans.iter().filter(|s| s.worker == w).collect();
            mine.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
            match (mine.first(), mine.last()) {
                (Some(first), Some(last)) => {
                    lead_s += first.start_s;
                    tail_s += call_s - last.end_s;
                    gap_s += mine
                        .windows(2)
                        .map(|p| p[1].start_s - p[0].end_s)
                        .sum::<f64>();
                }
                _ => tail_s += call_s,
            }
        }
        let mut costs: Vec<f64> = sim.last_step_costs_s().to_vec();
        costs.sort_by(|a, b| b.total_cmp(a));
        let mut load = vec![0.0f64; threads_n];
        for c in &costs {
            let k = (0..threads_n)
                .min_by(|&a, &b| load[a].total_cmp(&load[b]))
                .expect("at least one thread");
            load[k] += c;
        }
        let makespan = load.iter().cloned().fold(0.0, f64::max);
        oracle_tail_s += load.iter().map(|l| makespan - l).sum::<f64>();
    }
    let wall_s = t.elapsed().as_secs_f64();
    let rate = (steps * envs) as f64 / wall_s;
    let env_step_us = busy_s * 1e6 / (steps * envs) as f64;
    let utilisation = busy_s / (in_step_s * threads_n as f64);
    println!(
        "{{\"envs\":{envs},\"threads\":{threads},\"steps\":{steps},\"ctrl_steps_per_s\":{rate:.1},\"wall_s\":{wall_s:.4},\"in_step_s\":{in_step_s:.4},\"busy_s\":{busy_s:.4},\"env_step_us\":{env_step_us:.1},\"utilisation\":{utilisation:.4},\"lead_s\":{lead_s:.4},\"gap_s\":{gap_s:.4},\"tail_s\":{tail_s:.4},\"oracle_tail_s\":{oracle_tail_s:.4}}}"
    );
}

/// The x86-64 level this binary was compiled for (the highest whose key features are all on):
/// rates from different levels differ by up to 1.5× with equal digests, so the JSON line says
/// which one it measured.
fn build_level() -> &'static str {
    if cfg!(all(
        target_feature = "avx512f",
        target_feature = "avx512bw",
        target_feature = "avx512dq",
        target_feature = "avx512vl"
    )) {
        "x86-64-v4"
    } else if cfg!(all(target_feature = "avx2", target_feature = "fma")) {
        "x86-64-v3"
    } else {
        "portable"
    }
}

fn main() {
    let (preset, config) = config_from_args();
    if std::env::args().any(|a| a == "--vec-only") {
        return vec_only(&config);
    }
    let envs: usize = arg("--envs", "8").parse().expect("--envs is an integer");
    let eps: usize = arg("--episodes", "4")
        .parse()
        .expect("--episodes is an integer");

    let (free_us, _) = physics_step_us(&config, [0.0; 6], 0.0);
    let (contact_us, pen_c) = physics_step_us(&config, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0);
    let corner = [
        0.2,
        0.2,
        0.2,
        0.5f64.to_radians(),
        0.5f64.to_radians(),
        0.5f64.to_radians(),
    ];
    let (wedged_us, pen_w) = physics_step_us(&config, corner, 0.5);
    println!(
        "physics step: free {free_us:.1} µs, one-wall contact {contact_us:.1} µs, wedged {wedged_us:.1} µs"
    );

    let mut env = AssemblyEnv::new(config.clone()).expect("valid config");
    let n = 200;
    let t = Instant::now();
    for s in 0..n {
        env.reset(s);
    }
    let reset_us = t.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!(
        "reset (the cell re-inserted, held, then a {:.0} ms approach: one control period): {reset_us:.1} µs",
        config.init.approach_s * 1e3
    );

    let (r1, pen1, succ1, digest) = episodes(&config, envs, 1, eps);
    let (r2, pen2, _, digest2) = episodes(&config, envs, 2, eps);
    assert_eq!(
        digest, digest2,
        "1 and 2 threads must give bit-identical trajectories"
    );
    println!(
        "episodes ({envs} envs x {eps}): 1 thread {r1:.0} ctrl steps/s, 2 threads {r2:.0} ctrl steps/s ({:.2}x), success {:.0} %",
        r2 / r1,
        succ1 * 100.0
    );

    // Rapier sets dominate; measured from the snapshot clones' heap use is not exposed, so
    // estimate from the allocator: build many envs and divide resident growth.
    let bytes_per_env = resident_bytes_per_env(&config);
    let max_pen = pen1.max(pen2).max(pen_c).max(pen_w);
    println!("max penetration {max_pen:.2} µm; memory {bytes_per_env:.0} B/env");
    println!(
        "{{\"preset\":\"{preset}\",\"build_level\":\"{}\",\"ctrl_steps_per_s_1t\":{r1:.1},\"ctrl_steps_per_s_2t\":{r2:.1},\"reset_us\":{reset_us:.2},\"max_penetration_um\":{max_pen:.3},\"bytes_per_env\":{bytes_per_env:.0},\"physics_free_us\":{free_us:.2},\"physics_contact_us\":{contact_us:.2},\"physics_wedged_us\":{wedged_us:.2},\"digest\":\"{digest:016x}\"}}",
        build_level()
    );
}

fn rss_bytes() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map(|pages| pages * 4096.0)
        .unwrap_or(f64::NAN)
}

fn resident_bytes_per_env(config: &SimConfig) -> f64 {
    let before = rss_bytes();
    let envs: Vec<AssemblyEnv> = (0..64)
        .map(|_| AssemblyEnv::new(config.clone()).expect("valid"))
        .collect();
    let after = rss_bytes();
    drop(envs);
    (after - before) / 64.0
}
