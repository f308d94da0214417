//! The plant of every preset: stiffness at the sensor point, K̂, the loop gains K̂_i·k_i at
//! a = 0 and the coupled loop's largest eigenvalue, with the paper's literal K̂ and with the
//! preset's own (tuned) K̂. `docs/physics.md` ("The family") prints this table, and
//! `tests/physics/plant.rs` checks the table's numbers against `SimConfig::loop_gains`.
//!
//! `cargo run --release -p pead-sim --example plant [-- --preset NAME]` (default: every preset).

use pead_sim::config::LITERAL_K_HAT;
use pead_sim::{PRESETS, SimConfig};

#[allow(dead_code)]
mod common;
use common::arg;

fn gains(v: &[f64; 6]) -> String {
    let parts: Vec<String> = v.iter().map(|g| format!("{g:.3}")).collect();
    parts.join(" / ")
}

fn main() {
    let only = arg("--preset", "");
    println!(
        "| preset | tool mm | centre mm | k at S: x, y, z N/m; rx, ry, rz N·m/rad | K̂ (mm/N ×3, rad/(N·m) ×3) | loop gains x / y / z / rx / ry / rz | coupled | literal K̂: loop gains | coupled | torsion/bending k_rz/k_rx |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for name in PRESETS.iter().filter(|n| only.is_empty() || **n == only) {
        let c = SimConfig::preset(name).expect("a listed preset");
        let mut literal = c.clone();
        literal.compliance.k_hat = LITERAL_K_HAT;
        let k = c.stiffness_at_sensor();
        let kh: Vec<String> = c
            .compliance
            .k_hat
            .iter()
            .map(|v| format!("{v:.3e}"))
            .collect();
        println!(
            "| {name} | {} | {} | {:.3e}, {:.3e}, {:.3e}; {:.0}, {:.0}, {:.0} | {} | {} | {:.3} | {} | {:.3} | {:.3} |",
            c.geometry.tool_length_mm,
            c.geometry.compliance_centre_mm,
            k[0],
            k[1],
            k[2],
            k[3],
            k[4],
            k[5],
            kh.join(", "),
            gains(&c.loop_gains()),
            c.loop_gain_radius(),
            gains(&literal.loop_gains()),
            literal.loop_gain_radius(),
            c.physics.coupling_stiffness[5] / c.physics.coupling_stiffness[3],
        );
    }
}
