//! Offline constant-velocity planner (eq. 6).
//!
//! The paper writes p_p = [0, 0, L/step, 0, 0, 0] along its insertion axis. Our z
//! points up and insertion is along −z, so the z entry here is −L/step.
//!
//! The plan stops at the target depth L: a planner that kept going past L would
//! drive the pegs into the hole floor on the last step. Clamping keeps the final
//! step an arrival, not an impact.

use crate::Vec6;
use crate::config::PlannerConfig;

/// Planned insertion per step, L/step, in mm (positive; 0.6 mm by default).
pub fn planner_step_mm(cfg: &PlannerConfig) -> f64 {
    cfg.target_depth_mm / f64::from(cfg.target_steps)
}

/// Eq. 6 in our frame: `[0, 0, −L/step, 0, 0, 0]` (mm, rad per step).
pub fn planner_output(cfg: &PlannerConfig) -> Vec6 {
    [0.0, 0.0, -planner_step_mm(cfg), 0.0, 0.0, 0.0]
}

/// Planned depth (mm, positive into the hole) after `step` steps from
/// `start_depth_mm`: min(start + step·L/step, L). It never plans deeper than L.
pub fn planned_depth_mm(cfg: &PlannerConfig, start_depth_mm: f64, step: u32) -> f64 {
    (start_depth_mm + f64::from(step) * planner_step_mm(cfg)).min(cfg.target_depth_mm)
}

/// Eq. 6 with the stop at L applied: the planner output for a step that begins
/// at `planned_depth_mm` (mm). The z entry is −min(L/step, L − depth), never
/// positive, so the last step only covers what is left to L.
pub fn clamped_planner_output(cfg: &PlannerConfig, planned_depth_mm: f64) -> Vec6 {
    let remaining = (cfg.target_depth_mm - planned_depth_mm).max(0.0);
    [
        0.0,
        0.0,
        -planner_step_mm(cfg).min(remaining),
        0.0,
        0.0,
        0.0,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1e-12;

    #[test]
    fn default_step_is_l_over_steps_0_6_mm() {
        assert!((planner_step_mm(&PlannerConfig::default()) - 0.6).abs() < EPS);
    }

    #[test]
    fn output_moves_down_along_z_only() {
        let out = planner_output(&PlannerConfig::default());
        assert!((out[2] + 0.6).abs() < EPS);
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(out[i], 0.0);
        }
    }

    #[test]
    fn planned_depth_grows_linearly_from_the_start() {
        let cfg = PlannerConfig::default();
        assert_eq!(planned_depth_mm(&cfg, 1.5, 0), 1.5);
        assert!((planned_depth_mm(&cfg, 0.0, 10) - 6.0).abs() < EPS);
        assert!((planned_depth_mm(&cfg, 0.0, 50) - 30.0).abs() < EPS);
    }

    #[test]
    fn planned_depth_stops_at_target_depth() {
        let cfg = PlannerConfig::default();
        assert_eq!(planned_depth_mm(&cfg, 0.0, 60), 30.0);
        assert_eq!(planned_depth_mm(&cfg, 2.0, 50), 30.0);
        assert_eq!(planned_depth_mm(&cfg, 2.0, u32::MAX), 30.0);
    }

    #[test]
    fn clamped_output_shortens_the_last_step_and_then_stops() {
        let cfg = PlannerConfig::default();
        assert!((clamped_planner_output(&cfg, 0.0)[2] + 0.6).abs() < EPS);
        assert!((clamped_planner_output(&cfg, 29.8)[2] + 0.2).abs() < 1e-9);
        assert_eq!(clamped_planner_output(&cfg, 30.0)[2], 0.0);
        assert_eq!(clamped_planner_output(&cfg, 31.0)[2], 0.0);
    }
}
