//! Whole-config validation: every field against its schema range (`keys::SCHEMA`, the one
//! place per-field bounds live), then the rules that tie fields together, then the work
//! budget that keeps every native call bounded.

use crate::config::SimConfig;
use crate::keys::SCHEMA;
use crate::world::SETTLE_STEPS;
use pead_controller::ConfigError;

impl SimConfig {
    /// Checks every field against its schema bound (`keys::SCHEMA`), then the rules that tie
    /// fields together; the error names the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for spec in SCHEMA {
            spec.check(&self.get(spec.key).expect("every schema key is gettable"))?;
        }
        self.compliance.validate()?;
        let g = &self.geometry;
        if g.peg_positions_mm.is_empty() {
            return Err(ConfigError::Empty {
                field: "geometry.peg_positions_mm".into(),
            });
        }
        if g.peg_positions_mm.len() > MAX_PEGS {
            return Err(ConfigError::OutsideBound {
                field: "geometry.peg_positions_mm".into(),
                value: g.peg_positions_mm.len() as f64,
                range: format!("[1, {MAX_PEGS}] pegs"),
            });
        }
        let out_of_range = |field: &str, value: f64, min: f64, max: f64| {
            Err(ConfigError::OutOfRange {
                field: field.into(),
                value,
                min,
                max,
            })
        };
        let chamfer_max = g.block_margin_mm.min(g.hole_depth_mm);
        if g.chamfer_mm >= chamfer_max {
            return out_of_range("geometry.chamfer_mm", g.chamfer_mm, 0.0, chamfer_max);
        }
        if g.peg_side_mm >= g.hole_side_mm {
            return out_of_range("geometry.peg_side_mm", g.peg_side_mm, 0.0, g.hole_side_mm);
        }
        // Holes closer than one hole side would merge into one pocket.
        let min_gap = 2.0 * (g.hole_side_mm + g.chamfer_mm);
        for (i, a) in g.peg_positions_mm.iter().enumerate() {
            for b in &g.peg_positions_mm[i + 1..] {
                let gap = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
                if gap < min_gap {
                    let field = format!("geometry.peg_positions_mm[{i}]");
                    return out_of_range(&field, gap, min_gap, f64::INFINITY);
                }
            }
        }
        let p = &self.physics;
        let ratio = p.control_period_s / p.dt_s;
        if ratio < 1.0 || (ratio - ratio.round()).abs() > 1e-6 {
            return out_of_range(
                "physics.control_period_s",
                p.control_period_s,
                p.dt_s,
                f64::INFINITY,
            );
        }
        // A reset takes one control period of its world (its world-mates step meanwhile).
        if self.init.approach_s > p.control_period_s {
            return out_of_range(
                "init.approach_s",
                self.init.approach_s,
                0.0,
                p.control_period_s,
            );
        }
        let fit = g.hole_depth_mm.min(g.peg_length_mm);
        if self.init.initial_depth_mm >= fit {
            return out_of_range(
                "init.initial_depth_mm",
                self.init.initial_depth_mm,
                0.0,
                fit,
            );
        }
        if self.planner.target_depth_mm > g.hole_depth_mm {
            return out_of_range(
                "planner.target_depth_mm",
                self.planner.target_depth_mm,
                0.0,
                g.hole_depth_mm,
            );
        }
        self.work().check()
    }

    /// The solver work one construction, one reset and one control step of an env cost.
    pub fn work(&self) -> Work {
        let p = &self.physics;
        let per_step = (p.solver_iterations * p.pgs_iterations) as f64;
        let period = (p.control_period_s / p.dt_s).round() * per_step;
        Work {
            build: SETTLE_STEPS as f64 * per_step,
            // The approach and the hold to the end of the control period.
            reset: period,
            control_step: period,
        }
    }
}

/// The most pegs (and holes) a layout may hold: each adds colliders and contact manifolds.
pub const MAX_PEGS: usize = 8;

/// The most solver passes one reset or one control step of one env may cost. A solver pass
/// (one PGS iteration over one substep) costs about 1 µs on this task, so the budget keeps
/// every call under about a second per env: a config that validates never hangs
/// construction or a step. The paper preset costs 1 500 per step.
pub const MAX_WORK_PER_CALL: f64 = 1e6;

/// Above this many solver passes per control step (20x the paper preset's) a config is
/// valid but slow; the bindings warn before building it.
pub const SLOW_WORK_PER_STEP: f64 = 3e4;

/// Solver passes (PGS iterations × substeps × physics steps) per call of one env.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// Building and settling the world.
    pub build: f64,
    /// One reset (the approach to the start pose and the hold to the end of the control
    /// period: a control step's work).
    pub reset: f64,
    /// One control step.
    pub control_step: f64,
}

impl Work {
    fn check(&self) -> Result<(), ConfigError> {
        let over = |what, fields, work: f64| {
            (work > MAX_WORK_PER_CALL).then_some(ConfigError::OverBudget {
                what,
                fields,
                work,
                max: MAX_WORK_PER_CALL,
            })
        };
        let step = "physics.control_period_s / physics.dt_s x physics.solver_iterations x physics.pgs_iterations";
        match over("a control step or reset", step, self.control_step) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Whether a control step costs more than [`SLOW_WORK_PER_STEP`].
    pub fn is_slow(&self) -> bool {
        self.control_step > SLOW_WORK_PER_STEP
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PRESETS;

    #[test]
    fn presets_validate_and_cost_well_under_the_budget() {
        for name in PRESETS {
            let c = SimConfig::preset(name).unwrap();
            c.validate().unwrap();
            assert!(!c.work().is_slow(), "{name}: {:?}", c.work());
        }
    }

    #[test]
    fn a_valid_but_endless_step_is_over_budget() {
        let mut c = SimConfig::paper();
        c.physics.solver_iterations = 64;
        c.physics.pgs_iterations = 64;
        c.physics.dt_s = 1e-5;
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("a control step") && e.contains("physics.dt_s"),
            "{e}"
        );
    }

    #[test]
    fn a_reset_longer_than_a_control_period_is_rejected_by_name() {
        let mut c = SimConfig::paper();
        c.init.approach_s = 10.0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("init.approach_s"), "{e}");
        c.init.approach_s = c.physics.control_period_s;
        c.validate().unwrap();
    }

    #[test]
    fn too_many_pegs_are_rejected_by_name() {
        let mut c = SimConfig::paper();
        c.geometry.peg_positions_mm = (0..9).map(|i| [30.0 * i as f64, 0.0]).collect();
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("geometry.peg_positions_mm") && e.contains("[1, 8]"),
            "{e}"
        );
    }

    /// A field name and the edit that breaks it.
    type Case = (&'static str, fn(&mut SimConfig));

    #[test]
    fn invalid_fields_are_rejected_by_name() {
        let cases: [Case; 5] = [
            ("physics.friction", |c| c.physics.friction = f64::NAN),
            ("geometry.peg_positions_mm", |c| {
                c.geometry.peg_positions_mm.clear()
            }),
            ("physics.coupling_stiffness[5]", |c| {
                c.physics.coupling_stiffness[5] = -1.0
            }),
            ("geometry.peg_side_mm", |c| c.geometry.peg_side_mm = 10.0),
            ("physics.control_period_s", |c| {
                c.physics.control_period_s = 0.0505
            }),
        ];
        for (field, spoil) in cases {
            let mut c = SimConfig::paper();
            spoil(&mut c);
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
    }
}
