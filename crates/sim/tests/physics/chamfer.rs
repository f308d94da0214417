//! A hole chamfer guides a peg group that starts offset above the holes; without one the same
//! group rests on the rim. Penetration stays ≤ 10 µm either way.

use crate::common;
use pead_sim::SimConfig;

/// Depth reached after pushing the group, offset 0.15 mm in x, 1.5 mm down from 1 mm above the
/// block, and the worst penetration.
fn push_offset_group(chamfer_mm: f64) -> (f64, f64) {
    let mut c = SimConfig::paper_isotropic();
    c.geometry.chamfer_mm = chamfer_mm;
    c.init.initial_depth_mm = 0.0;
    let mut e = common::env(c);
    let ee = e.scene().ee;
    let mut pose = *e.world().bodies[ee].position();
    pose.translation.z += 1e-3;
    let mut pen = common::move_to(&mut e, pose, 100);
    pose.translation.x += 0.15e-3;
    pen = pen.max(common::move_to(&mut e, pose, 100));
    pose.translation.z -= 2.5e-3;
    pen = pen
        .max(common::move_to(&mut e, pose, 1500))
        .max(common::hold(&mut e, pose, 500));
    (e.peg_depth_mm(), pen)
}

#[test]
fn a_half_millimetre_chamfer_guides_an_offset_group_into_the_holes() {
    let (depth, pen) = push_offset_group(0.5);
    // Past the 0.5 mm chamfer into the bore proper. The group then wedges (≈ 0.75 mm): with the
    // robot held 0.1 mm off the holes and no compliance law, the coupling's lateral pull tilts
    // the pegs into two-point contact, which is the jamming a real stiff robot shows.
    assert!(
        depth > 0.6,
        "depth {depth} mm: the chamfer should have guided the pegs in"
    );
    assert!(pen <= common::MAX_PENETRATION_M, "penetration {pen}");
}

#[test]
fn without_a_chamfer_the_same_group_rests_on_the_rim() {
    let (depth, pen) = push_offset_group(0.0);
    assert!(
        depth < 0.01,
        "depth {depth} mm: pegs entered without a chamfer"
    );
    assert!(pen <= common::MAX_PENETRATION_M, "penetration {pen}");
}
