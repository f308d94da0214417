//! The solver-contact filter (`physics.solver_contact_gap_mm`) only removes work: predicted
//! contacts that cannot close within a step stay out of the solver, and a pre-loaded corner
//! episode runs the same with and without it.

use crate::common;
use pead_sim::{AssemblyEnv, SimConfig};

/// (narrow-phase points within the prediction distance, solver contacts) after one step.
fn contact_counts(e: &AssemblyEnv) -> (usize, usize) {
    let pred = e.world().integration_parameters.prediction_distance();
    let (mut points, mut solver) = (0, 0);
    for pair in e.world().narrow_phase.contact_pairs() {
        for m in pair.manifolds() {
            points += m.points.iter().filter(|p| p.dist <= pred).count();
            solver += m.data.solver_contacts.len();
        }
    }
    (points, solver)
}

fn unfiltered() -> SimConfig {
    let mut c = SimConfig::paper_isotropic();
    c.physics.solver_contact_gap_mm = c.physics.prediction_distance_mm;
    c
}

#[test]
fn predicted_contacts_out_of_reach_stay_out_of_the_solver() {
    // Aligned pegs at rest: every wall is within the prediction distance, none is touched.
    let mut all = common::env(unfiltered());
    all.reset_with_error(&[0.0; 6]);
    all.physics_step();
    let (points, solver) = contact_counts(&all);
    assert!(
        points >= 24,
        "the walls are in prediction range: {points} points"
    );
    assert_eq!(
        solver, points,
        "with the filter off every predicted point is solved"
    );

    let mut filtered = common::env(SimConfig::paper_isotropic());
    filtered.reset_with_error(&[0.0; 6]);
    filtered.physics_step();
    let (points_f, solver_f) = contact_counts(&filtered);
    assert_eq!(points_f, points, "detection is unchanged");
    assert!(
        solver_f * 4 <= points_f,
        "{solver_f} of {points_f} predicted points reached the solver"
    );

    // Pressed against a wall, the touching points are solved.
    let ee = filtered.scene().ee;
    let mut pose = *filtered.world().bodies[ee].position();
    pose.translation.x += 0.15e-3;
    common::move_to(&mut filtered, pose, 100);
    common::hold(&mut filtered, pose, 50);
    let (_, solver_pressed) = contact_counts(&filtered);
    assert!(
        solver_pressed >= 3 * 2,
        "{solver_pressed} solver contacts on three walls"
    );
}

/// (success, peak |F| N, steps) of a fixed-K̂ episode from `error`.
fn episode(e: &mut AssemblyEnv, error: &[f64; 6]) -> (bool, f64, u32) {
    e.reset_with_error(error);
    loop {
        let s = e.step(&[0.0; 6]).expect("finite action");
        if s.terminated || s.truncated {
            return (s.info.success, s.info.peak_force_n, s.info.steps);
        }
    }
}

#[test]
fn preloaded_corner_episodes_end_the_same_with_and_without_the_filter() {
    // Contact with friction is sensitive: one slip a step earlier shifts a trajectory, so the
    // comparison is per episode outcome and over the set, not sample by sample.
    let (mut all, mut filtered) = (
        common::env(unfiltered()),
        common::env(SimConfig::paper_isotropic()),
    );
    let r = 0.5f64.to_radians();
    let (mut peak_a, mut peak_b) = (0.0, 0.0);
    for corner in (0..64u32).step_by(8) {
        let err: [f64; 6] = std::array::from_fn(|i| {
            let s = if corner >> i & 1 == 1 { 1.0 } else { -1.0 };
            s * if i < 3 { 0.2 } else { r }
        });
        let (sa, fa, na) = episode(&mut all, &err);
        let (sb, fb, nb) = episode(&mut filtered, &err);
        assert_eq!(sa, sb, "corner {corner}: success");
        assert!(na.abs_diff(nb) <= 1, "corner {corner}: {na} vs {nb} steps");
        (peak_a, peak_b) = (peak_a + fa, peak_b + fb);
    }
    eprintln!(
        "mean peak |F|: unfiltered {:.3} N, filtered {:.3} N",
        peak_a / 8.0,
        peak_b / 8.0
    );
    assert!(
        (peak_a - peak_b).abs() <= 0.03 * peak_a,
        "{peak_a} vs {peak_b}"
    );
}
