//! Probe for issue 23: N cells in one Rapier world against one cell per world.
//!
//! Every contact of a cell shares its one dynamic body (the peg group), so Rapier gives each of
//! its manifolds its own colour and a 4-lane SIMD bundle with one lane used. Cells in one world
//! (Rapier 0.36 solves all awake bodies as one island) can fill the other lanes with other
//! cells' manifolds of the same colour. Collision groups keep the cells apart, so they share
//! the place and the coordinates of a one-cell world. The probe drives each cell's flange along
//! a scripted path (to a corner error, then down, no controller) and prints, per N, the wall
//! time per cell and physics step and whether every cell's peg trajectory is bit-identical to
//! the same cell alone in its own world.
//!
//! `cargo run --release -p pead-sim --example shared_world [-- --cells 1,2,4,8 --steps 600]`
//! `--offset-m D` spreads the cells D apart along x; `--components 1` prints, per cell, the pose
//! components at its first differing step; `--dump 1` prints cell 0's pairs, manifolds, solver
//! contacts and impulses after the first two steps (diff two runs to see what differs). Build
//! with `--features canonical-colours` for the colouring that makes cells independent.
//! `--reset-check 1` puts one cell of a 2-cell world back to its settled state alone and checks
//! that the reset is history-free and leaves the other cell alone.
//! Instructions: `valgrind --tool=callgrind` on `--cells N --steps S --check 0` at two S,
//! differenced (docs/physics.md, "Several cells in one world").

use pead_sim::SimConfig;
use pead_sim::contact_filter::ContactFilter;
use pead_sim::env::SETTLE_STEPS as SETTLE;
use pead_sim::rapier::prelude::*;
use pead_sim::scene::{self, SceneInfo, real, vector};

mod common;
use common::{arg, config_from_args};
use std::time::Instant;

/// Each cell's own contact filter, found by the pair's dynamic body.
struct Filters(Vec<ContactFilter>);

impl PhysicsHooks for Filters {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (b1, b2) = (ctx.rigid_body1, ctx.rigid_body2);
        if let Some(f) = self
            .0
            .iter()
            .find(|f| Some(f.body) == b1 || Some(f.body) == b2)
        {
            f.modify_solver_contacts(ctx);
        }
    }
}

/// The corner error of cell `k`: ±0.2 mm and ±0.5° per axis by the bits of `k`.
fn corner(k: usize) -> [f64; 6] {
    std::array::from_fn(|i| {
        let s = if (k >> i) & 1 == 1 { -1.0 } else { 1.0 };
        s * if i < 3 { 0.2e-3 } else { 0.5f64.to_radians() }
    })
}

/// One cell's settled state, to put it back alone (`--reset-check 1`).
struct CellSnapshot {
    bodies: Vec<RigidBody>,
    colliders: Vec<(Collider, usize)>,
    joint: ImpulseJoint,
}

struct Shared {
    world: PhysicsWorld,
    cells: Vec<SceneInfo>,
    filters: Filters,
    /// `filters` as they were before the current step's record, for the hook.
    before: Filters,
    starts: Vec<Pose>,
}

impl Shared {
    /// `n` cells in one world, settled as `AssemblyEnv::new` settles one.
    fn new(config: &SimConfig, n: usize) -> Self {
        let (mut world, info) = scene::build(config);
        let mut cells = vec![info];
        for k in 1..n {
            let g = Group::from_bits_truncate(1 << (k % 32));
            cells.push(scene::build_into(
                &mut world,
                config,
                InteractionGroups::new(g, g, InteractionTestMode::And),
            ));
        }
        // The first cell keeps `all()` groups only when alone; with company it takes group 0.
        if n > 1 {
            let g = Group::from_bits_truncate(1);
            let hs: Vec<ColliderHandle> = world.colliders.iter().map(|(h, _)| h).collect();
            for h in hs {
                let c = &mut world.colliders[h];
                let body = c.parent();
                if body == Some(cells[0].pegs) || body == Some(cells[0].block) {
                    c.set_collision_groups(InteractionGroups::new(g, g, InteractionTestMode::And));
                }
            }
        }
        // `--offset-m D`: cell k is moved k·D along x, out of the others' AABBs (D = 0: all in
        // one place, apart only by their collision groups).
        let offset_m: f64 = arg("--offset-m", "0")
            .parse()
            .expect("--offset-m is a distance");
        if offset_m != 0.0 {
            for (k, c) in cells.iter().enumerate().skip(1) {
                for b in [c.block, c.pegs, c.ee] {
                    let mut p = *world.bodies[b].position();
                    p.translation.x += real(k as f64 * offset_m);
                    world.bodies[b].set_position(p, true);
                }
            }
        }
        let filters = Filters(
            cells
                .iter()
                .map(|c| ContactFilter::new(&config.physics, c.pegs))
                .collect(),
        );
        let starts = cells
            .iter()
            .map(|c| *world.bodies[c.ee].position())
            .collect();
        let mut s = Self {
            world,
            cells,
            before: Filters(filters.0.clone()),
            filters,
            starts,
        };
        for _ in 0..SETTLE {
            s.step();
        }
        s
    }

    fn step(&mut self) {
        // The hook sees each filter as it was before this step's record (as `env::physics_step`
        // does); the copy reuses one buffer, so the measured loop allocates nothing of its own.
        self.before.0.clone_from(&self.filters.0);
        for f in &mut self.filters.0 {
            f.record(&self.world.bodies);
        }
        self.world.step_with_events(&self.before, &());
    }

    /// The flange of every cell at physics step `t` of the scripted path: to its corner error
    /// over 20 steps, then down at 1 µm per step (1 mm/s at 1 ms).
    fn drive(&mut self, first: usize, t: usize) {
        for (k, c) in self.cells.iter().enumerate() {
            let e = corner(first + k);
            let a = (t as f64 / 20.0).min(1.0);
            let down = t.saturating_sub(20) as f64 * 1e-6;
            let s = self.starts[k];
            let pose = Pose::from_parts(
                s.translation + vector(e[0] * a, e[1] * a, e[2] * a - down),
                Rotation::from_scaled_axis(vector(e[3] * a, e[4] * a, e[5] * a)) * s.rotation,
            );
            self.world.bodies[c.ee].set_next_kinematic_position(pose);
        }
    }

    /// Cell `k`'s settled state: its bodies, its colliders in creation order (with the index of
    /// their parent in `bodies`) and its joint.
    fn snapshot(&self, k: usize) -> CellSnapshot {
        let c = &self.cells[k];
        let handles = [c.block, c.pegs, c.ee];
        let mut colliders: Vec<(ColliderHandle, Collider, usize)> = self
            .world
            .colliders
            .iter()
            .filter_map(|(h, col)| {
                let parent = handles.iter().position(|b| Some(*b) == col.parent())?;
                Some((h, col.clone(), parent))
            })
            .collect();
        colliders.sort_by_key(|(h, _, _)| h.into_raw_parts().0);
        CellSnapshot {
            bodies: handles
                .iter()
                .map(|h| self.world.bodies[*h].clone())
                .collect(),
            colliders: colliders.into_iter().map(|(_, c, p)| (c, p)).collect(),
            joint: self
                .world
                .impulse_joints
                .get(c.joint)
                .expect("the cell's joint")
                .clone(),
        }
    }

    /// Puts cell `k` back to `snap` inside the shared world: the joint, the colliders (last
    /// first) and the bodies (last first) are removed, then re-inserted in creation order, so
    /// the arenas hand back the same indices; the pairs start cold, the joint keeps its
    /// settled impulses. Panics if a handle index changes.
    fn reset_cell(&mut self, k: usize, snap: &CellSnapshot, config: &SimConfig) {
        let c = self.cells[k].clone();
        self.world.remove_impulse_joint(c.joint);
        let mut mine: Vec<ColliderHandle> = self
            .world
            .colliders
            .iter()
            .filter(|(_, col)| {
                [c.block, c.pegs, c.ee]
                    .iter()
                    .any(|b| Some(*b) == col.parent())
            })
            .map(|(h, _)| h)
            .collect();
        mine.sort_by_key(|h| h.into_raw_parts().0);
        let old: Vec<u32> = mine.iter().map(|h| h.into_raw_parts().0).collect();
        for h in mine.iter().rev() {
            self.world.remove_collider(*h);
        }
        for b in [c.ee, c.pegs, c.block] {
            self.world.remove_body(b);
        }
        let bodies: Vec<RigidBodyHandle> = snap
            .bodies
            .iter()
            .map(|b| self.world.insert_body(b.clone()))
            .collect();
        assert_eq!(
            bodies
                .iter()
                .map(|h| h.into_raw_parts().0)
                .collect::<Vec<_>>(),
            [c.block, c.pegs, c.ee]
                .iter()
                .map(|h| h.into_raw_parts().0)
                .collect::<Vec<_>>()
        );
        let new: Vec<u32> = snap
            .colliders
            .iter()
            .map(|(col, p)| {
                self.world
                    .insert_collider(col.clone(), Some(bodies[*p]))
                    .into_raw_parts()
                    .0
            })
            .collect();
        assert_eq!(new, old, "collider indices come back in creation order");
        let joint = self
            .world
            .insert_impulse_joint(bodies[2], bodies[1], snap.joint.data);
        self.world
            .impulse_joints
            .get_mut(joint, false)
            .expect("just inserted")
            .impulses = snap.joint.impulses;
        let cell = &mut self.cells[k];
        (cell.block, cell.pegs, cell.ee, cell.joint) = (bodies[0], bodies[1], bodies[2], joint);
        self.filters.0[k] = ContactFilter::new(&config.physics, bodies[1]);
    }

    /// Cell 0's pairs, manifolds, solver contacts and impulses after step `t` (`--dump 1`).
    fn dump(&self, t: usize) {
        let c = &self.cells[0];
        for (h, col) in self.world.colliders.iter() {
            if col.parent() != Some(c.pegs) {
                continue;
            }
            for pair in self.world.narrow_phase.contact_pairs_with(h) {
                for (mi, m) in pair.manifolds().iter().enumerate() {
                    let sc: Vec<String> = m
                        .data
                        .solver_contacts
                        .iter()
                        .map(|s| format!("d{:.3e}", f64::from(s.dist)))
                        .collect();
                    let imp: Vec<String> = m
                        .points
                        .iter()
                        .map(|p| format!("{:.4e}", f64::from(p.data.impulse)))
                        .collect();
                    println!(
                        "t{t} pair {:?}-{:?} m{mi} pts {} n {:?} solver {:?} imp {:?}",
                        pair.collider1.into_raw_parts(),
                        pair.collider2.into_raw_parts(),
                        m.points.len(),
                        m.data.normal,
                        sc,
                        imp
                    );
                }
            }
        }
    }

    /// Runs the path; returns each cell's peg-group pose bits after every step.
    fn run(&mut self, first: usize, steps: usize) -> Vec<Vec<u64>> {
        let mut traj = vec![Vec::new(); self.cells.len()];
        let dump = arg("--dump", "0") == "1";
        for t in 1..=steps {
            self.drive(first, t);
            self.step();
            if dump && t <= 2 {
                self.dump(t);
            }
            for (k, c) in self.cells.iter().enumerate() {
                let p = self.world.bodies[c.pegs].position();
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
    let sizes: Vec<usize> = arg("--cells", "1,2,4,8")
        .split(',')
        .map(|s| s.parse().expect("--cells: comma-separated counts"))
        .collect();
    let check = arg("--check", "1") == "1";
    let most = *sizes.iter().max().expect("one size");
    println!("preset {preset}, {steps} physics steps per cell");
    // Each cell alone in its own world: the reference trajectories.
    let alone: Vec<Vec<u64>> = if check {
        (0..most)
            .map(|k| Shared::new(&config, 1).run(k, steps).remove(0))
            .collect()
    } else {
        Vec::new()
    };
    if arg("--reset-check", "0") == "1" {
        reset_check(&config, steps, &alone);
        return;
    }
    let mut largest: Option<Vec<Vec<u64>>> = None;
    for &n in sizes.iter().rev() {
        let mut shared = Shared::new(&config, n);
        let t = Instant::now();
        let traj = shared.run(0, steps);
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

/// A 2-cell world runs the path, cell 1 is put back to its settled state alone, and both run the
/// path again from its start (cell 0 from where it stands): is cell 1's second run its one-cell
/// world's run, and is cell 0's the same as in a world where cell 1 was not reset?
fn reset_check(config: &SimConfig, steps: usize, alone: &[Vec<u64>]) {
    let mut shared = Shared::new(config, 2);
    let snap = shared.snapshot(1);
    let first = shared.run(0, steps);
    shared.reset_cell(1, &snap, config);
    let second = shared.run(0, steps);
    shared.reset_cell(1, &snap, config);
    let third = shared.run(0, steps);
    let mut undisturbed = Shared::new(config, 2);
    let through: Vec<u64> = (0..2)
        .flat_map(|_| undisturbed.run(0, steps).remove(0))
        .collect();
    let vs = |a: &[u64], b: &[u64]| match divergence(a, b) {
        None => "bit-identical".to_string(),
        Some((step, at, max)) => format!("differs from step {step} ({at:.1e}, at most {max:.1e})"),
    };
    println!("cell 1, first run vs alone: {}", vs(&first[1], &alone[1]));
    println!(
        "cell 1, run after its reset vs alone: {}",
        vs(&second[1], &alone[1])
    );
    println!(
        "cell 1, run after a second reset vs after the first: {}",
        vs(&third[1], &second[1])
    );
    let cell0: Vec<u64> = first[0].iter().chain(&second[0]).copied().collect();
    println!(
        "cell 0 across cell 1's reset vs without it: {}",
        vs(&cell0, &through)
    );
}
