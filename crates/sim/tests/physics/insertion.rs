//! Episodes under the fixed-gain compliance controller: aligned pegs slide in freely, every
//! sign corner of the paper's initial error stays finite and bounded, and the compliance law
//! relieves the lateral force it starts with (on the isotropic plant); on the `paper-edge` plant
//! (the `paper` plant of 0.2) the fixed K̂ fails at the negative corner where a 6-D constant
//! gain succeeds.

use crate::common;
use pead_sim::{AssemblyEnv, SimConfig};

#[test]
fn zero_error_insertion_slides_to_full_depth_with_under_1n() {
    let mut e = common::env(SimConfig::paper_edge());
    e.reset_with_error(&[0.0; 6]);
    loop {
        let r = e.step(&[0.0; 6]).expect("finite action");
        let f = common::norm3(&r.obs[6..9]);
        if !r.terminated {
            assert!(
                f < 1.0,
                "step {}: |F| = {f} N before bottoming",
                r.info.steps
            );
        }
        assert!(r.info.max_penetration_um <= 10.0);
        if r.terminated || r.truncated {
            assert!(r.info.success, "{r:?}");
            assert!(r.info.depth_mm >= 29.9, "depth {}", r.info.depth_mm);
            break;
        }
    }
}

/// The no-tunnelling bound every physics test holds. The worst corner used to reach 17.4 µm
/// when the coupling's motor rows were left unconverged (one PGS iteration): a pre-loaded peg
/// snapped free across the clearance. With `pgs_iterations = 4` it stays at 7.8 µm.
const CORNER_PENETRATION_UM: f64 = 10.0;

fn run(e: &mut AssemblyEnv, err: &[f64; 6]) -> (Vec<[f64; 12]>, bool, f64) {
    run_with(e, err, &[0.0; 6])
}

fn run_with(e: &mut AssemblyEnv, err: &[f64; 6], action: &[f64; 6]) -> (Vec<[f64; 12]>, bool, f64) {
    let mut obs = vec![e.reset_with_error(err)];
    loop {
        let r = e.step(action).expect("no divergence");
        assert!(
            r.info.max_penetration_um <= CORNER_PENETRATION_UM,
            "error {err:?}: {} µm",
            r.info.max_penetration_um
        );
        obs.push(r.obs);
        if r.terminated || r.truncated {
            return (obs, r.info.success, r.info.max_penetration_um);
        }
    }
}

#[test]
fn all_64_error_corners_stay_finite_bounded_and_relieve_lateral_force() {
    let mut e = common::env(SimConfig::paper_isotropic());
    let (p, r) = (0.2, 0.5f64.to_radians());
    let mut successes = 0;
    let mut preloaded = 0;
    let mut worst_pen: f64 = 0.0;
    for corner in 0..64u32 {
        let err: [f64; 6] = std::array::from_fn(|i| {
            let s = if corner >> i & 1 == 1 { 1.0 } else { -1.0 };
            s * if i < 3 { p } else { r }
        });
        let (obs, success, pen) = run(&mut e, &err);
        worst_pen = worst_pen.max(pen);
        successes += success as usize;
        for o in &obs {
            assert!(o.iter().all(|v| v.is_finite()), "corner {corner}: {o:?}");
            assert!(
                common::norm3(&o[6..9]) < 200.0,
                "corner {corner}: exploded {o:?}"
            );
        }
        let lateral = |o: &[f64; 12]| (o[6] * o[6] + o[7] * o[7]).sqrt();
        let start = lateral(&obs[0]);
        let later = obs[3..obs.len().min(10)]
            .iter()
            .map(lateral)
            .fold(0.0, f64::max);
        // Some corners' translation and rotation errors cancel at the walls: no pre-load.
        if start > 1.0 {
            preloaded += 1;
            assert!(
                later < 0.5 * start,
                "corner {corner}: lateral {start} N → {later} N"
            );
        } else {
            assert!(
                later < 1.0,
                "corner {corner}: lateral {start} N → {later} N"
            );
        }
        assert!(e.stats().steps > 0);
    }
    assert!(
        preloaded >= 32,
        "only {preloaded}/64 corners pre-load the walls: test is vacuous"
    );
    eprintln!(
        "fixed K̂ succeeded on {successes}/64 corners, {preloaded} pre-loaded, worst penetration {worst_pen:.2} µm"
    );
}

/// The best 6-D constant action of `docs/physics.md` ("The paper-edge preset"): stiff bending
/// compliance, softer torsion.
const BEST_6D: [f64; 6] = [0.05, 0.15, 0.8, 0.8, 0.8, -0.3];

#[test]
fn on_the_paper_edge_plant_fixed_k_hat_fails_the_negative_corner_and_a_6d_gain_succeeds() {
    let mut e = common::env(SimConfig::paper_edge());
    let (p, r) = (0.2, 0.5f64.to_radians());
    let negative: [f64; 6] = std::array::from_fn(|i| -if i < 3 { p } else { r });
    let (_, fixed_ok, _) = run(&mut e, &negative);
    assert!(
        !fixed_ok,
        "fixed K̂ should fail at the negative corner (Fig. 8)"
    );
    let (obs, ok, pen) = run_with(&mut e, &negative, &BEST_6D);
    assert!(
        ok && obs.len() > 40,
        "the 6-D gain should insert: {} steps",
        obs.len()
    );
    assert!(pen <= CORNER_PENETRATION_UM, "{pen} µm");
}

#[test]
fn on_the_paper_edge_plant_all_64_corners_stay_finite_and_within_the_penetration_bound() {
    let mut e = common::env(SimConfig::paper_edge());
    let (p, r) = (0.2, 0.5f64.to_radians());
    let mut successes = 0;
    for corner in 0..64u32 {
        let err: [f64; 6] = std::array::from_fn(|i| {
            let s = if corner >> i & 1 == 1 { 1.0 } else { -1.0 };
            s * if i < 3 { p } else { r }
        });
        // `run_with` asserts the penetration bound at every step.
        let (obs, success, _) = run_with(&mut e, &err, &BEST_6D);
        successes += success as usize;
        assert!(
            obs.iter().flatten().all(|v| v.is_finite()),
            "corner {corner}"
        );
    }
    assert!(
        successes >= 60,
        "the 6-D gain inserted only {successes}/64 corners"
    );
}
