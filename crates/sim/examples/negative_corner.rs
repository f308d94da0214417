//! The paper's negative corner [−0.2 mm ×3, −0.5° ×3] under fixed K̂ and the best 6-D constant
//! gain (`tests/physics/insertion.rs`), control step by control step: the peak |F| and |M| the sensor saw
//! and whether the episode overloaded. On `paper-edge` fixed K̂ overloads at the first step by a
//! small margin (2.01 N·m against the 2 N·m limit), which makes this corner a sharp probe of how
//! the coupling's transient is integrated; `--set physics.solver_iterations=N` and
//! `--set physics.pgs_iterations=N` show how it converges.
//!
//! `cargo run --release -p pead-sim --example negative_corner -- --preset paper-edge`

use pead_sim::AssemblyEnv;

mod common;
use common::config_from_args;

/// The best 6-D constant action of `docs/physics.md` ("The paper-edge preset").
const BEST_6D: [f64; 6] = [0.05, 0.15, 0.8, 0.8, 0.8, -0.3];

fn main() {
    let (preset, config) = config_from_args();
    let (p, r) = (0.2, 0.5f64.to_radians());
    let corner: [f64; 6] = std::array::from_fn(|i| -if i < 3 { p } else { r });
    for (name, action) in [("fixed K̂", [0.0; 6]), ("best 6-D", BEST_6D)] {
        let mut env = AssemblyEnv::new(config.clone()).expect("valid config");
        env.reset_with_error(&corner);
        loop {
            let s = env.step(&action).expect("finite action");
            let i = s.info;
            println!(
                "{preset} {name}, step {}: peak |F| {:.3} N, peak |M| {:.4} N·m, depth {:.2} mm{}",
                i.steps,
                i.peak_force_n,
                i.peak_moment_nm,
                i.depth_mm,
                if i.overload {
                    ", overload"
                } else if i.success {
                    ", success"
                } else {
                    ""
                }
            );
            if s.terminated || s.truncated || i.steps >= 3 {
                break;
            }
        }
    }
}
