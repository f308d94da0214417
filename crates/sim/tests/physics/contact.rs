//! Quasi-static equilibrium: with the pegs pressed on the hole floor or against a wall, the
//! tared sensor wrench equals the contact wrench on the pegs (μ = 0, so normal impulses are all
//! of it), and nothing penetrates more than 10 µm.

use crate::common;
use pead_sim::{SimConfig, sensor};

fn frictionless() -> pead_sim::AssemblyEnv {
    let mut c = SimConfig::paper_isotropic();
    c.physics.friction = 0.0;
    c.init.initial_depth_mm = 10.0;
    common::env(c)
}

fn assert_balance(e: &pead_sim::AssemblyEnv) {
    let s = sensor::tared_wrench(e.world(), e.scene());
    let c = common::contact_wrench_on_pegs(e);
    for k in 0..3 {
        let tol = (0.01 * c[k].abs()).max(0.05);
        assert!(
            (s[k] - c[k]).abs() <= tol,
            "F{k}: sensor {} vs contacts {} ({s:?} / {c:?})",
            s[k],
            c[k]
        );
    }
    for k in 3..6 {
        let tol = (0.01 * c[k].abs()).max(0.05 * 0.03);
        assert!(
            (s[k] - c[k]).abs() <= tol,
            "M{}: sensor {} vs contacts {}",
            k - 3,
            s[k],
            c[k]
        );
    }
}

#[test]
fn pressing_on_the_hole_floor_balances_sensor_and_contacts() {
    let mut e = frictionless();
    let ee = e.scene().ee;
    let mut pose = *e.world().bodies[ee].position();
    // 20 mm down to the floor, then 0.2 mm further: ≈ 20 N of push.
    pose.translation.z -= 20.2e-3;
    let pen = common::move_to(&mut e, pose, 2000).max(common::hold(&mut e, pose, 300));
    assert!(pen <= common::MAX_PENETRATION_M, "penetration {pen}");
    let s = sensor::tared_wrench(e.world(), e.scene());
    assert!(s[2] > 10.0, "the floor pushes the pegs up: Fz {}", s[2]);
    assert_balance(&e);
}

#[test]
fn pushing_sideways_against_a_wall_balances_sensor_and_contacts() {
    let mut e = frictionless();
    let ee = e.scene().ee;
    let mut pose = *e.world().bodies[ee].position();
    pose.translation.x += 0.15e-3;
    let pen = common::move_to(&mut e, pose, 200).max(common::hold(&mut e, pose, 300));
    assert!(pen <= common::MAX_PENETRATION_M, "penetration {pen}");
    let s = sensor::tared_wrench(e.world(), e.scene());
    assert!(
        s[0] < -3.0,
        "the wall pushes the pegs back in −x: Fx {}",
        s[0]
    );
    assert_balance(&e);
}

#[test]
fn a_peg_group_offset_1mm_rests_on_the_top_face_under_a_50n_push() {
    let mut c = SimConfig::paper_isotropic();
    c.init.initial_depth_mm = 0.0;
    let mut e = common::env(c);
    let ee = e.scene().ee;
    let mut pose = *e.world().bodies[ee].position();
    pose.translation.z += 1e-3;
    common::move_to(&mut e, pose, 100);
    pose.translation.x += 1e-3;
    common::move_to(&mut e, pose, 100);
    // Press down: 0.5 mm of coupling deflection at 1e5 N/m ≈ 50 N.
    pose.translation.z -= 1.5e-3;
    let pen = common::move_to(&mut e, pose, 500).max(common::hold(&mut e, pose, 1000));
    let s = sensor::tared_wrench(e.world(), e.scene());
    assert!(s[2] > 45.0, "pushing with ≈ 50 N: Fz {}", s[2]);
    assert!(
        e.peg_depth_mm() < 0.01,
        "pegs entered the block: depth {} mm",
        e.peg_depth_mm()
    );
    assert!(pen <= common::MAX_PENETRATION_M, "penetration {pen}");
}
