//! Throughput of the default task: physics-step cost by contact state, whole-episode control
//! steps per second on 1 and 2 threads, reset cost, memory per env. Ends with one JSON line.
//!
//! `cargo run --release -p pead-sim --example throughput [-- --preset hard --envs 8 --episodes 4]`

use pead_sim::{AssemblyEnv, SimConfig, VecSim};
use std::time::Instant;

fn arg(name: &str, default: &str) -> String {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
        .unwrap_or_else(|| default.to_string())
}

/// Mean µs per physics step while holding the robot at a pose (free / in contact / wedged).
fn physics_step_us(config: &SimConfig, error: [f64; 6], push_mm: f64) -> (f64, f64) {
    let mut env = AssemblyEnv::new(config.clone()).expect("valid config");
    env.reset_with_error(&error);
    let info = env.scene().clone();
    let mut pose = *env.world().bodies[info.ee].position();
    pose.translation.z -= push_mm * 1e-3;
    let w = env.world_mut();
    w.bodies[info.ee].set_next_kinematic_position(pose);
    for _ in 0..50 {
        w.step();
    }
    let n = 2000;
    let t = Instant::now();
    for _ in 0..n {
        w.step();
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / n as f64;
    (us, env.max_penetration_m() * 1e6)
}

fn episodes(config: &SimConfig, envs: usize, threads: usize, episodes: usize) -> (f64, f64, f64) {
    let mut sim = VecSim::new(config.clone(), envs, threads).expect("valid config");
    let mut steps = 0usize;
    let mut max_pen: f64 = 0.0;
    let mut success = 0usize;
    let t = Instant::now();
    for ep in 0..episodes {
        let seeds: Vec<u64> = (0..envs as u64).map(|i| 1000 * ep as u64 + i).collect();
        sim.reset(&seeds).expect("seeds match");
        let mut live = vec![true; envs];
        while live.iter().any(|&l| l) {
            // Finished envs are reset to keep the batch full, as a training loop would.
            for (i, l) in live.iter().enumerate() {
                if !l && sim.envs()[i].is_done() {
                    sim.reset_one(i, 7_000_000 + (ep * envs + i) as u64).expect("index");
                }
            }
            let res = sim.step(&vec![[0.0; 6]; envs]).expect("finite actions");
            for (i, r) in res.iter().enumerate() {
                if live[i] {
                    steps += 1;
                    max_pen = max_pen.max(r.info.max_penetration_um);
                    if r.terminated || r.truncated {
                        live[i] = false;
                        success += r.info.success as usize;
                    }
                }
            }
        }
    }
    let rate = steps as f64 / t.elapsed().as_secs_f64();
    (rate, max_pen, success as f64 / (episodes * envs) as f64)
}

fn main() {
    let preset = arg("--preset", "paper");
    let mut config = SimConfig::preset(&preset).expect("preset is paper or hard");
    // Parameter sweeps for docs/physics.md: PEAD_DT_S, PEAD_ITERS, PEAD_PRED_MM, PEAD_FREQ_HZ.
    let env_f64 = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().expect("number"));
    if let Some(v) = env_f64("PEAD_DT_S") { config.physics.dt_s = v; }
    if let Some(v) = env_f64("PEAD_ITERS") { config.physics.solver_iterations = v as usize; }
    if let Some(v) = env_f64("PEAD_PRED_MM") { config.physics.prediction_distance_mm = v; }
    if let Some(v) = env_f64("PEAD_FREQ_HZ") { config.physics.contact_frequency_hz = v; }
    if let Some(v) = env_f64("PEAD_PGS") { config.physics.pgs_iterations = v as usize; }
    config.validate().expect("valid overrides");
    let envs: usize = arg("--envs", "8").parse().expect("--envs is an integer");
    let eps: usize = arg("--episodes", "4").parse().expect("--episodes is an integer");

    let (free_us, _) = physics_step_us(&config, [0.0; 6], 0.0);
    let (contact_us, pen_c) = physics_step_us(&config, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0);
    let corner = [0.2, 0.2, 0.2, 0.5f64.to_radians(), 0.5f64.to_radians(), 0.5f64.to_radians()];
    let (wedged_us, pen_w) = physics_step_us(&config, corner, 0.5);
    println!("physics step: free {free_us:.1} µs, one-wall contact {contact_us:.1} µs, wedged {wedged_us:.1} µs");

    let mut env = AssemblyEnv::new(config.clone()).expect("valid config");
    let n = 200;
    let t = Instant::now();
    for s in 0..n {
        env.reset(s);
    }
    let reset_us = t.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!("reset (snapshot restore + {:.0} ms approach): {reset_us:.1} µs", config.init.approach_s * 1e3);

    let (r1, pen1, succ1) = episodes(&config, envs, 1, eps);
    let (r2, pen2, _) = episodes(&config, envs, 2, eps);
    println!("episodes ({envs} envs x {eps}): 1 thread {r1:.0} ctrl steps/s, 2 threads {r2:.0} ctrl steps/s ({:.2}x), success {:.0} %", r2 / r1, succ1 * 100.0);

    // Rapier sets dominate; measured from the snapshot clones' heap use is not exposed, so
    // estimate from the allocator: build many envs and divide resident growth.
    let bytes_per_env = resident_bytes_per_env(&config);
    let max_pen = pen1.max(pen2).max(pen_c).max(pen_w);
    println!("max penetration {max_pen:.2} µm; memory {bytes_per_env:.0} B/env");
    println!(
        "{{\"preset\":\"{preset}\",\"ctrl_steps_per_s_1t\":{r1:.1},\"ctrl_steps_per_s_2t\":{r2:.1},\"reset_us\":{reset_us:.2},\"max_penetration_um\":{max_pen:.3},\"bytes_per_env\":{bytes_per_env:.0},\"physics_free_us\":{free_us:.2},\"physics_contact_us\":{contact_us:.2},\"physics_wedged_us\":{wedged_us:.2}}}"
    );
}

fn rss_bytes() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|v| v.parse::<f64>().ok()))
        .map(|pages| pages * 4096.0)
        .unwrap_or(f64::NAN)
}

fn resident_bytes_per_env(config: &SimConfig) -> f64 {
    let before = rss_bytes();
    let envs: Vec<AssemblyEnv> = (0..64).map(|_| AssemblyEnv::new(config.clone()).expect("valid")).collect();
    let after = rss_bytes();
    drop(envs);
    (after - before) / 64.0
}
