//! The presets' plants: every preset validates, `paper-edge` is the 0.2 `paper` plant field for
//! field, and the loop gains that `docs/physics.md` ("The family") tabulates are what
//! `SimConfig::loop_gains` and `loop_gain_radius` give (the table is printed by
//! `cargo run --release -p pead-sim --example plant`).

use pead_sim::config::LITERAL_K_HAT;
use pead_sim::{PRESETS, SimConfig};

/// (preset, loop gains x, y, z, rx, ry, rz at its own K̂, coupled radius, the same with the
/// paper's literal K̂), to the 3 decimals of the docs table.
#[rustfmt::skip]
const TABLE: &[(&str, [f64; 6], f64, [f64; 6], f64)] = &[
    ("paper", [0.435, 0.622, 0.011, 0.622, 0.416, 0.036], 1.200, [0.168, 0.240, 0.004, 2.244, 1.501, 0.130], 2.455 ),
    ("paper-edge", [0.800, 0.640, 0.032, 0.800, 0.640, 2.000], 2.000, [0.800, 0.640, 0.032, 0.800, 0.640, 2.000], 2.000 ),
    ("paper-isotropic", [0.800, 0.800, 0.008, 0.800, 0.800, 0.800], 0.800, [0.800, 0.800, 0.008, 0.800, 0.800, 0.800], 0.800 ),
    ("hard", [0.800, 0.640, 0.032, 0.800, 0.640, 2.000], 2.000, [0.800, 0.640, 0.032, 0.800, 0.640, 2.000], 2.000 ),
    ("cell-tool-20", [0.660, 0.943, 0.017, 0.943, 0.456, 0.378], 1.200, [0.168, 0.240, 0.004, 0.324, 0.157, 0.130], 0.369 ),
    ("cell-tool-100", [0.462, 0.661, 0.012, 0.661, 0.411, 0.095], 1.200, [0.168, 0.240, 0.004, 0.900, 0.560, 0.130], 1.073 ),
    ("cell-torsion-stiff", [0.435, 0.622, 0.011, 0.622, 0.416, 0.100], 1.200, [0.168, 0.240, 0.004, 2.244, 1.501, 0.360], 2.455 ),
    ("cell-torsion-soft", [0.435, 0.622, 0.011, 0.622, 0.416, 0.012], 1.200, [0.168, 0.240, 0.004, 2.244, 1.501, 0.045], 2.455 ),
    ("cell-rigid-grasp", [0.730, 0.848, 0.011, 0.718, 0.848, 0.589], 1.200, [0.296, 0.344, 0.004, 9.986, 11.798, 8.200], 11.859 ),
    ("cell-xy-0.54", [0.336, 0.622, 0.011, 0.622, 0.330, 0.036], 1.200, [0.130, 0.240, 0.004, 2.244, 1.190, 0.130], 2.455 ),
    ("cell-sensor-bbox", [0.435, 0.622, 0.011, 0.622, 0.416, 0.036], 1.200, [0.168, 0.240, 0.004, 2.244, 1.501, 0.130], 2.455 ),
    ("cell-slip-limits", [0.435, 0.622, 0.011, 0.622, 0.416, 0.036], 1.200, [0.168, 0.240, 0.004, 2.244, 1.501, 0.130], 2.455 ),
];

#[test]
fn every_preset_validates() {
    for name in PRESETS {
        let c = SimConfig::preset(name).unwrap_or_else(|| panic!("{name} is listed but unknown"));
        c.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn the_docs_table_lists_every_preset_with_its_loop_gains() {
    assert_eq!(TABLE.len(), PRESETS.len());
    let close = |a: f64, b: f64| (a - b).abs() <= 5e-4 + 1e-9;
    for (name, gains, radius, literal, literal_radius) in TABLE {
        let c = SimConfig::preset(name).unwrap();
        let g = c.loop_gains();
        assert!(
            gains.iter().zip(&g).all(|(a, b)| close(*a, *b)),
            "{name}: {g:?}"
        );
        assert!(
            close(*radius, c.loop_gain_radius()),
            "{name}: {}",
            c.loop_gain_radius()
        );
        let mut l = c.clone();
        l.compliance.k_hat = LITERAL_K_HAT;
        let lg = l.loop_gains();
        assert!(
            literal.iter().zip(&lg).all(|(a, b)| close(*a, *b)),
            "{name} literal: {lg:?}"
        );
        assert!(
            close(*literal_radius, l.loop_gain_radius()),
            "{name} literal radius"
        );
    }
}

#[test]
fn paper_edge_is_the_0_2_paper_plant_and_hard_stays_on_it() {
    let e = SimConfig::preset("paper-edge").unwrap();
    assert_eq!(
        e.physics.coupling_stiffness,
        [1.0e5, 0.8e5, 4.0e5, 400.0, 320.0, 1000.0]
    );
    assert_eq!(e.compliance.k_hat, LITERAL_K_HAT);
    assert_eq!(e.geometry.tool_length_mm, 20.0);
    assert_eq!(e.geometry.compliance_centre_mm, 0.0);
    assert_eq!(e.loop_gains()[5], 2.0, "the yaw loop at the edge");
    let mut h = SimConfig::hard();
    h.physics.friction = e.physics.friction;
    h.init = e.init.clone();
    assert_eq!(h, e, "hard is paper-edge with μ 0.5 and twice the error");
    assert_eq!(SimConfig::paper_isotropic(), SimConfig::default());
}

#[test]
fn every_cell_member_is_tuned_by_the_rule() {
    for name in PRESETS
        .iter()
        .filter(|n| n.starts_with("cell-") || **n == "paper")
    {
        let c = SimConfig::preset(name).unwrap();
        let g = c.loop_gains();
        let kh = c.compliance.k_hat;
        assert!(
            kh[0] == kh[1] && kh[3] == kh[4] && kh[4] == kh[5],
            "{name}: one value per group"
        );
        assert!(
            (kh[2] / kh[0] - 0.01).abs() < 1e-12,
            "{name}: K̂_z = K̂_xy / 100"
        );
        assert!(g.iter().all(|v| *v <= 1.2 + 1e-9), "{name}: {g:?}");
        assert!(c.loop_gain_radius() <= 1.2 + 1e-9);
        // The rule binds: either a group's stiffest axis or the coupled loop is at 1.2.
        let top = g[0]
            .max(g[1])
            .max(g[3])
            .max(g[4])
            .max(g[5])
            .max(c.loop_gain_radius());
        assert!((top - 1.2).abs() < 1e-9, "{name}: {top}");
    }
}
