//! Probe for issue 23: N cells in one Rapier world (`SharedWorld`, as `VecSim` groups envs)
//! against one cell per world.
//!
//! Every contact of a cell shares its one dynamic body (the peg group), so Rapier gives each of
//! its manifolds its own colour and a 4-lane SIMD bundle with one lane used. Cells in one world
//! (Rapier 0.36 solves all awake bodies as one island) fill the other lanes with other cells'
//! manifolds of the same colour. The probe drives each cell's flange along a scripted path (to a
//! corner error, then down, no controller) and prints, per N, the wall time per cell and physics
//! step and whether every cell's peg trajectory is bit-identical to the same cell alone in its
//! own world.
//!
//! `cargo run --release -p pead-sim --example shared_world [-- --cells 1,2,4 --steps 600]`
//! `--offset-m D` spreads the cells D apart along x; `--components 1` prints, per cell, the pose
//! components at its first differing step.
//! Instructions: `valgrind --tool=callgrind` on `--cells N --steps S --check 0` at two S,
//! differenced (docs/physics.md, "Several cells in one world").

use pead_sim::SharedWorld;
use pead_sim::rapier::prelude::*;
use pead_sim::scene::{real, vector};

mod common;
use common::{arg, config_from_args};
use std::time::Instant;

/// The corner error of cell `k`: ±0.2 mm and ±0.5° per axis by the bits of `k`.
fn corner(k: usize) -> [f64; 6] {
    std::array::from_fn(|i| {
        let s = if (k >> i) & 1 == 1 { -1.0 } else { 1.0 };
        s * if i < 3 { 0.2e-3 } else { 0.5f64.to_radians() }
    })
}

/// `n` settled cells in one world; `--offset-m D` moves cell k by k·D along x.
fn shared(config: &pead_sim::SimConfig, n: usize) -> (SharedWorld, Vec<Pose>) {
    let mut s = SharedWorld::new(config.clone(), n).expect("valid config and cell count");
    let offset_m: f64 = arg("--offset-m", "0")
        .parse()
        .expect("--offset-m is a distance");
    let handles: Vec<_> = s.cells().iter().map(|c| c.scene().clone()).collect();
    if offset_m != 0.0 {
        for (k, c) in handles.iter().enumerate().skip(1) {
            for b in [c.block, c.pegs, c.ee] {
                let mut p = *s.world().bodies[b].position();
                p.translation.x += real(k as f64 * offset_m);
                s.world_mut().bodies[b].set_position(p, true);
            }
        }
    }
    let starts = handles
        .iter()
        .map(|c| *s.world().bodies[c.ee].position())
        .collect();
    (s, starts)
}

/// Runs the path: every flange to its corner error over 20 steps, then down at 1 µm per step
/// (1 mm/s at 1 ms); returns each cell's peg-group pose bits after every step.
fn run(s: &mut SharedWorld, starts: &[Pose], first: usize, steps: usize) -> Vec<Vec<u64>> {
    let cells: Vec<_> = s.cells().iter().map(|c| c.scene().clone()).collect();
    let mut traj = vec![Vec::new(); cells.len()];
    for t in 1..=steps {
        for (k, c) in cells.iter().enumerate() {
            let e = corner(first + k);
            let a = (t as f64 / 20.0).min(1.0);
            let down = t.saturating_sub(20) as f64 * 1e-6;
            let st = starts[k];
            let pose = Pose::from_parts(
                st.translation + vector(e[0] * a, e[1] * a, e[2] * a - down),
                Rotation::from_scaled_axis(vector(e[3] * a, e[4] * a, e[5] * a)) * st.rotation,
            );
            s.world_mut().bodies[c.ee].set_next_kinematic_position(pose);
        }
        s.physics_step();
        for (k, c) in cells.iter().enumerate() {
            let p = s.world().bodies[c.pegs].position();
            let q = p.rotation;
            traj[k].extend(
                [
                    p.translation.x,
                    p.translation.y,
                    p.translation.z,
                    q.x,
                    q.y,
                    q.z,
                    q.w,
                ]
                .map(|v| f64::from(v).to_bits()),
            );
        }
    }
    traj
}

/// Where two pose-bit trajectories first differ: (physics step, largest |Δ| of a pose component
/// at that step, largest |Δ| over the run), in m and quaternion units; `None` if bit-identical.
fn divergence(a: &[u64], b: &[u64]) -> Option<(usize, f64, f64)> {
    let d = |i: usize| (f64::from_bits(a[i]) - f64::from_bits(b[i])).abs();
    let first = (0..a.len()).find(|&i| a[i] != b[i])? / 7;
    let at = (first * 7..first * 7 + 7).map(d).fold(0.0, f64::max);
    if arg("--components", "0") == "1" {
        println!(
            "    step {} Δ per component (x y z m, qx qy qz qw): {:?}",
            first + 1,
            (first * 7..first * 7 + 7)
                .map(|i| format!("{:.1e}", d(i)))
                .collect::<Vec<_>>()
        );
    }
    Some((first + 1, at, (0..a.len()).map(d).fold(0.0, f64::max)))
}

fn main() {
    let (preset, config) = config_from_args();
    let steps: usize = arg("--steps", "600").parse().expect("--steps is a count");
    let sizes: Vec<usize> = arg("--cells", "1,2,4")
        .split(',')
        .map(|s| s.parse().expect("--cells: comma-separated counts"))
        .collect();
    let check = arg("--check", "1") == "1";
    let most = *sizes.iter().max().expect("one size");
    println!("preset {preset}, {steps} physics steps per cell");
    // Each cell alone in its own world: the reference trajectories.
    let alone: Vec<Vec<u64>> = if check {
        (0..most)
            .map(|k| {
                let (mut s, starts) = shared(&config, 1);
                run(&mut s, &starts, k, steps).remove(0)
            })
            .collect()
    } else {
        Vec::new()
    };
    let mut largest: Option<Vec<Vec<u64>>> = None;
    for &n in sizes.iter().rev() {
        let (mut s, starts) = shared(&config, n);
        let t = Instant::now();
        let traj = run(&mut s, &starts, 0, steps);
        let us = t.elapsed().as_secs_f64() * 1e6 / (steps * n) as f64;
        println!("cells {n}: {us:.2} µs per cell and physics step");
        if !check {
            continue;
        }
        for (k, tr) in traj.iter().enumerate() {
            let vs = |r: &[u64]| match divergence(tr, r) {
                None => "bit-identical".to_string(),
                Some((step, at, max)) => {
                    format!("differs from step {step} ({at:.1e}, at most {max:.1e})")
                }
            };
            let big = largest.as_ref().map_or(String::new(), |l| {
                format!("; vs the {}-cell world: {}", l.len(), vs(&l[k]))
            });
            println!("  cell {k}: vs alone: {}{big}", vs(&alone[k]));
        }
        largest.get_or_insert(traj);
    }
}
