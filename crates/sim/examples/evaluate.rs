//! Evaluates the fixed-gain compliance controller (K = K̂, action = 0) and a constant-gain sweep.
//!
//! `cargo run --release -p pead-sim --example evaluate -- --preset hard --episodes 1000`
//!
//! Options: `--preset paper|hard`, `--episodes N` (fixed K̂, seeds 0..N), `--sweep-episodes M`
//! (per sweep setting, seeds 0..M; 0 skips the sweep), `--sweep full|axes` (27 combinations or
//! the one-group-at-a-time settings), `--levels -0.8,0,0.8` (action values per group),
//! `--envs E`, `--threads T`.
//! `PEAD_*` environment variables override preset values (see `common::config_from_args`).
//! Ends with one JSON line: the fixed-K̂ summary.

use pead_controller::Vec6;
use pead_sim::VecSim;

mod common;
use common::{arg, config_from_args};

/// One finished episode.
#[derive(Debug, Clone, Copy, Default)]
struct Episode {
    success: bool,
    overload: bool,
    truncated: bool,
    peak_force_n: f64,
    peak_moment_nm: f64,
    steps: u32,
    ret: f64,
    /// RMS over the six axes of |initial error| / range, in [0, 1].
    error_frac: f64,
}

/// Aggregates over a set of episodes.
#[derive(Debug, Clone, Copy)]
struct Summary {
    n: usize,
    success: f64,
    overload: f64,
    truncated: f64,
    mean_f: f64,
    max_f: f64,
    mean_m: f64,
    max_m: f64,
    mean_steps: f64,
    mean_return: f64,
}

impl Summary {
    fn of(eps: &[Episode]) -> Self {
        let n = eps.len().max(1) as f64;
        let mean = |f: &dyn Fn(&Episode) -> f64| eps.iter().map(f).sum::<f64>() / n;
        let max = |f: &dyn Fn(&Episode) -> f64| eps.iter().map(f).fold(0.0, f64::max);
        Self {
            n: eps.len(),
            success: mean(&|e| e.success as u8 as f64),
            overload: mean(&|e| e.overload as u8 as f64),
            truncated: mean(&|e| e.truncated as u8 as f64),
            mean_f: mean(&|e| e.peak_force_n),
            max_f: max(&|e| e.peak_force_n),
            mean_m: mean(&|e| e.peak_moment_nm),
            max_m: max(&|e| e.peak_moment_nm),
            mean_steps: mean(&|e| f64::from(e.steps)),
            mean_return: mean(&|e| e.ret),
        }
    }
}

/// Runs seeds 0..n with the constant `action`, in rounds of one episode per env (as
/// `pead.rollout` does): an env whose episode has ended runs on, its results ignored, until the
/// round's last episode ends.
fn run(sim: &mut VecSim, n: usize, action: Vec6) -> Vec<Episode> {
    let envs = sim.len();
    let mut out = Vec::with_capacity(n);
    let init = sim.config().init.clone();
    let actions = vec![action; envs];
    for first in (0..n).step_by(envs) {
        // Envs past the last seed run a throw-away episode.
        let seeds: Vec<u64> = (0..envs).map(|i| (first + i) as u64).collect();
        let live = n.min(first + envs) - first;
        sim.reset(&seeds).expect("seed count matches");
        let errors: Vec<Vec6> = (0..envs)
            .map(|i| sim.initial_error(i).expect("index in range"))
            .collect();
        let mut ret = vec![0.0; envs];
        let mut done = vec![false; envs];
        while done[..live].iter().any(|d| !d) {
            let results = sim
                .step_autoreset(&actions)
                .expect("finite actions, no divergence");
            for (i, r) in results.iter().enumerate().take(live) {
                if done[i] || r.info.autoreset {
                    continue;
                }
                ret[i] += r.reward;
                if !(r.terminated || r.truncated) {
                    continue;
                }
                done[i] = true;
                let e = errors[i];
                let sq: f64 = (0..6)
                    .map(|k| {
                        let range = if k < 3 {
                            init.position_error_mm
                        } else {
                            init.rotation_error_rad
                        };
                        if range > 0.0 {
                            (e[k] / range).powi(2)
                        } else {
                            0.0
                        }
                    })
                    .sum();
                out.push(Episode {
                    success: r.info.success,
                    overload: r.info.overload,
                    truncated: r.truncated,
                    peak_force_n: r.info.peak_force_n,
                    peak_moment_nm: r.info.peak_moment_nm,
                    steps: r.info.steps,
                    ret: ret[i],
                    error_frac: (sq / 6.0).sqrt(),
                });
            }
        }
    }
    out
}

fn main() {
    let (preset, config) = config_from_args();
    let n: usize = arg("--episodes", "1000")
        .parse()
        .expect("--episodes is an integer");
    let sweep_n: usize = arg("--sweep-episodes", "64").parse().expect("integer");
    let full = arg("--sweep", "full") == "full";
    let envs: usize = arg("--envs", "16").parse().expect("--envs is an integer");
    let threads: usize = arg("--threads", "2")
        .parse()
        .expect("--threads is an integer");
    let (p, ph, ep) = (&config.init, &config.physics, &config.episode);
    println!(
        "preset {preset}: mu {}, init ±{} mm ±{:.2}°, stiffness {:?} N/m, N·m/rad, limits {} N {} N·m",
        ph.friction,
        p.position_error_mm,
        p.rotation_error_rad.to_degrees(),
        ph.coupling_stiffness,
        ep.force_limit_n,
        ep.moment_limit_nm
    );
    let mut sim = VecSim::new(config.clone(), envs, threads).expect("valid config");

    let t = std::time::Instant::now();
    let eps = run(&mut sim, n, [0.0; 6]);
    let s = Summary::of(&eps);
    println!(
        "fixed K̂ (action 0), {} episodes, {:.0} s:",
        s.n,
        t.elapsed().as_secs_f64()
    );
    println!(
        "  success {:.1} %, overload {:.1} %, truncated {:.1} %",
        100.0 * s.success,
        100.0 * s.overload,
        100.0 * s.truncated
    );
    println!("  peak |F| mean {:.2} N, max {:.2} N", s.mean_f, s.max_f);
    println!(
        "  peak |M| mean {:.3} N·m, max {:.3} N·m",
        s.mean_m, s.max_m
    );
    println!(
        "  mean steps {:.1}, mean return {:.3}",
        s.mean_steps, s.mean_return
    );
    println!("  by RMS |error|/range:      bin  episodes  success  overload  truncated");
    let edges = [0.0, 0.45, 0.6, 0.75, 1.0];
    for w in edges.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        let bin: Vec<Episode> = eps
            .iter()
            .copied()
            .filter(|e| e.error_frac >= lo && (e.error_frac < hi || hi == 1.0))
            .collect();
        let bs = Summary::of(&bin);
        if bs.n == 0 {
            continue;
        }
        println!(
            "                             {lo:.2}-{hi:.2} {:8} {:7.1}% {:8.1}% {:9.1}%",
            bs.n,
            100.0 * bs.success,
            100.0 * bs.overload,
            100.0 * bs.truncated
        );
    }

    // The paper's two corner errors (Fig. 7 / 8): every axis at +range or at −range, fixed K̂.
    let mut corner_env = pead_sim::AssemblyEnv::new(config.clone()).expect("valid config");
    let mut corners = Vec::new();
    for (name, sign) in [("positive", 1.0), ("negative", -1.0)] {
        let err: Vec6 = std::array::from_fn(|k| {
            sign * if k < 3 {
                p.position_error_mm
            } else {
                p.rotation_error_rad
            }
        });
        corner_env.reset_with_error(&err);
        let mut ret = 0.0;
        let r = loop {
            let r = corner_env.step(&[0.0; 6]).expect("finite action");
            ret += r.reward;
            if r.terminated || r.truncated {
                break r;
            }
        };
        println!(
            "  {name} corner: {}, {} steps, return {ret:.3}, peak |F| {:.2} N, |M| {:.3} N·m",
            if r.info.success {
                "success"
            } else if r.info.overload {
                "overload"
            } else {
                "truncated"
            },
            r.info.steps,
            r.info.peak_force_n,
            r.info.peak_moment_nm
        );
        corners.push((name, r.info.success, ret));
    }

    if sweep_n > 0 {
        let levels: Vec<f64> = arg("--levels", "-0.8,0,0.8")
            .split(',')
            .map(|v| {
                v.parse()
                    .expect("--levels is a comma-separated list of numbers")
            })
            .collect();
        let mut settings: Vec<[f64; 3]> = Vec::new();
        for &dp in &levels {
            for &dz in &levels {
                for &dor in &levels {
                    let nonzero = [dp, dz, dor].iter().filter(|v| **v != 0.0).count();
                    if full || nonzero <= 1 {
                        settings.push([dp, dz, dor]);
                    }
                }
            }
        }
        println!("constant-gain sweep, {sweep_n} episodes each (seeds 0..{sweep_n}):");
        println!(
            "    Δp    Δz    Δo   return  success  overload  trunc  mean|F| N  mean|M| N·m  steps"
        );
        let mut best: Option<([f64; 3], Summary)> = None;
        for g in settings {
            let a = [g[0], g[0], g[1], g[2], g[2], g[2]];
            let r = Summary::of(&run(&mut sim, sweep_n, a));
            println!(
                "  {:+.1}  {:+.1}  {:+.1}  {:7.3}  {:6.1}%  {:7.1}%  {:4.1}%  {:9.2}  {:11.3}  {:5.1}",
                g[0],
                g[1],
                g[2],
                r.mean_return,
                100.0 * r.success,
                100.0 * r.overload,
                100.0 * r.truncated,
                r.mean_f,
                r.mean_m,
                r.mean_steps
            );
            if best.is_none_or(|(_, b)| r.mean_return > b.mean_return) {
                best = Some((g, r));
            }
        }
        if let Some((g, r)) = best {
            println!(
                "best constant gain by return: Δp {:+.1} Δz {:+.1} Δo {:+.1}: return {:.3}, success {:.1} %",
                g[0],
                g[1],
                g[2],
                r.mean_return,
                100.0 * r.success
            );
        }
    }

    println!(
        "{{\"preset\":\"{preset}\",\"episodes\":{},\"success_rate\":{:.4},\"overload_rate\":{:.4},\"truncation_rate\":{:.4},\"peak_force_mean_n\":{:.3},\"peak_force_max_n\":{:.3},\"peak_moment_mean_nm\":{:.4},\"peak_moment_max_nm\":{:.4},\"mean_steps\":{:.2},\"mean_return\":{:.4},\"corner_positive_success\":{},\"corner_negative_success\":{}}}",
        s.n,
        s.success,
        s.overload,
        s.truncated,
        s.mean_f,
        s.max_f,
        s.mean_m,
        s.max_m,
        s.mean_steps,
        s.mean_return,
        corners[0].1,
        corners[1].1
    );
}
