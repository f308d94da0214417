//! The solver-contact filter (`physics.solver_contact_gap_mm`) only removes work: predicted
//! contacts that cannot close within a step stay out of the solver, and a pre-loaded corner
//! episode runs the same with and without it.

mod common;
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
    let mut c = SimConfig::paper();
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
    assert!(points >= 24, "the walls are in prediction range: {points} points");
    assert_eq!(solver, points, "with the filter off every predicted point is solved");

    let mut filtered = common::env(SimConfig::paper());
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
    assert!(solver_pressed >= 3 * 2, "{solver_pressed} solver contacts on three walls");
}

#[test]
fn a_preloaded_corner_episode_is_the_same_with_and_without_the_filter() {
    let r = 0.5f64.to_radians();
    let corner = [0.2, -0.2, 0.2, r, -r, r];
    let run = |config: SimConfig| {
        let mut e = common::env(config);
        let mut obs = vec![e.reset_with_error(&corner)];
        loop {
            let s = e.step(&[0.0; 6]).expect("finite action");
            obs.push(s.obs);
            if s.terminated || s.truncated {
                return (obs, s.info);
            }
        }
    };
    let (a, info_a) = run(unfiltered());
    let (b, info_b) = run(SimConfig::paper());
    assert_eq!(a.len(), b.len(), "episode lengths");
    assert_eq!(info_a.success, info_b.success);
    let (mut df, mut dm, mut dp): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(&b) {
        dp = (0..6).map(|k| (x[k] - y[k]).abs()).fold(dp, f64::max);
        df = (6..9).map(|k| (x[k] - y[k]).abs()).fold(df, f64::max);
        dm = (9..12).map(|k| (x[k] - y[k]).abs()).fold(dm, f64::max);
    }
    eprintln!("max difference: pose {dp:.2e}, force {df:.3} N, moment {dm:.4} N·m");
    assert!(dp < 1e-3 && df < 0.2 && dm < 0.01, "pose {dp}, force {df} N, moment {dm} N·m");
    assert!((info_a.peak_force_n - info_b.peak_force_n).abs() < 0.02 * info_a.peak_force_n);
}
