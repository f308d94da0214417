//! Compliance law (eq. 7, 10, 11) and its discrete stability check.
//!
//! The agent's action a scales the base gains: K = diag((a + a_n)·K̂ + K̂), and
//! the commanded correction is p_c = K·A·(F − F_rfr), a motion in mm and rad per
//! control step. A is taken diagonal; see the crate docs for its sign.

use crate::Vec6;
use crate::config::ComplianceConfig;

/// Clamps each action entry to [lb, ub] (dimensionless).
///
/// NaN entries stay NaN, so a broken policy shows up downstream instead of
/// silently becoming a bound. Expects lb ≤ ub (a validated config guarantees it).
pub fn clamp_action(action: &Vec6, lb: f64, ub: f64) -> Vec6 {
    action.map(|a| if a.is_nan() { a } else { a.max(lb).min(ub) })
}

/// Eq. 10: gains K_i = a_i·k̂_i + k̂_i (mm/N or rad/(N·m), like `k_hat`).
///
/// Exploration noise must already be added to `action`, and the caller clamps
/// first, so that gains stay within [(1 + lb)·k̂, (1 + ub)·k̂].
pub fn compliance_gains(k_hat: &Vec6, action: &Vec6) -> Vec6 {
    std::array::from_fn(|i| action[i] * k_hat[i] + k_hat[i])
}

/// Eq. 11: p_c = K·A·(F − F_rfr) with K = diag(`gains`) and A = diag(`direction`).
///
/// `wrench` and `f_ref` in N and N·m; the result is mm for x, y, z and rad for
/// rx, ry, rz, per control step.
pub fn compliance_correction(gains: &Vec6, direction: &Vec6, wrench: &Vec6, f_ref: &Vec6) -> Vec6 {
    std::array::from_fn(|i| gains[i] * direction[i] * (wrench[i] - f_ref[i]))
}

/// Eq. 10 then 11 with `cfg`: clamps `action` (noise included) to the bounds,
/// forms the gains and returns the correction (mm, rad per step).
pub fn compliance_step(cfg: &ComplianceConfig, action: &Vec6, wrench: &Vec6) -> Vec6 {
    let gains = compliance_gains(
        &cfg.k_hat,
        &clamp_action(action, cfg.action_lb, cfg.action_ub),
    );
    compliance_correction(&gains, &cfg.direction, wrench, &cfg.f_ref)
}

/// Dimensionless loop gain g = (1 + a)·k̂·stiffness of one axis in contact with
/// a spring of `stiffness` (N/mm with k̂ in mm/N, or N·m/rad with rad/(N·m)).
///
/// The discrete closed loop x_{k+1} = x_k − g·x_k contracts iff 0 < g < 2; this
/// checks whether a unit reading of K̂ is plausible against a contact model.
pub fn loop_gain(k_hat_entry: f64, action: f64, stiffness: f64) -> f64 {
    (1.0 + action) * k_hat_entry * stiffness
}

/// Stiffest contact (N/mm or N·m/rad) for which the loop stays stable at the
/// largest gain, i.e. where the loop gain reaches 2: 2 / ((1 + ub)·k̂).
pub fn max_stable_stiffness(k_hat_entry: f64, action_ub: f64) -> f64 {
    2.0 / ((1.0 + action_ub) * k_hat_entry)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PAPER_K_HAT;

    const EPS: f64 = 1e-12;

    fn close(a: &Vec6, b: &Vec6) -> bool {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= EPS * (1.0 + y.abs()))
    }

    #[test]
    fn clamp_keeps_inside_and_cuts_outside() {
        let out = clamp_action(&[0.0, 0.5, -0.5, 0.9, -2.0, 0.8], -0.8, 0.8);
        assert_eq!(out, [0.0, 0.5, -0.5, 0.8, -0.8, 0.8]);
    }

    #[test]
    fn clamp_lets_nan_through() {
        assert!(
            clamp_action(&[f64::NAN; 6], -0.8, 0.8)
                .iter()
                .all(|a| a.is_nan())
        );
    }

    #[test]
    fn zero_action_gives_base_gains() {
        assert_eq!(compliance_gains(&PAPER_K_HAT, &[0.0; 6]), PAPER_K_HAT);
    }

    #[test]
    fn action_scales_each_gain_by_one_plus_a() {
        let gains = compliance_gains(&PAPER_K_HAT, &[0.8, -0.8, 0.5, 0.0, -0.5, 0.25]);
        let want = [
            1.8 * 8e-3,
            0.2 * 8e-3,
            1.5 * 8e-5,
            2e-3,
            0.5 * 2e-3,
            1.25 * 2e-3,
        ];
        assert!(close(&gains, &want), "{gains:?}");
    }

    #[test]
    fn correction_is_gain_times_direction_times_force_error() {
        let gains = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let dir = [1.0, -1.0, 1.0, -1.0, 1.0, 0.5];
        let wrench = [1.0, 1.0, 2.0, 0.5, -1.0, 4.0];
        let f_ref = [0.0, 0.0, 1.0, 0.0, 0.0, 2.0];
        let out = compliance_correction(&gains, &dir, &wrench, &f_ref);
        assert_eq!(out, [1.0, -2.0, 3.0, -2.0, -5.0, 6.0]);
    }

    #[test]
    fn ten_newtons_at_base_gain_move_0_08_mm() {
        let out = compliance_correction(
            &PAPER_K_HAT,
            &[1.0; 6],
            &[10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &[0.0; 6],
        );
        assert!((out[0] - 0.08).abs() < EPS);
    }

    #[test]
    fn identity_direction_moves_away_from_a_wall() {
        // Wall pushes the pegs −x; sensor reads −x; robot must retreat −x.
        let out = compliance_correction(
            &PAPER_K_HAT,
            &[1.0; 6],
            &[-5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &[0.0; 6],
        );
        assert!(out[0] < 0.0);
        let flipped = compliance_correction(
            &PAPER_K_HAT,
            &[-1.0; 6],
            &[5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &[0.0; 6],
        );
        assert_eq!(out, flipped);
    }

    #[test]
    fn wrench_equal_to_reference_gives_no_correction() {
        let w = [1.0, -2.0, 3.0, -0.1, 0.2, -0.3];
        assert_eq!(
            compliance_correction(&PAPER_K_HAT, &[1.0; 6], &w, &w),
            [0.0; 6]
        );
    }

    #[test]
    fn compliance_step_clamps_before_forming_gains() {
        let cfg = ComplianceConfig::default();
        let wrench = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let out = compliance_step(&cfg, &[5.0, 0.0, 0.0, 0.0, 0.0, 0.0], &wrench);
        assert!((out[0] - 1.8 * 8e-3 * 10.0).abs() < EPS);
    }

    #[test]
    fn loop_gain_of_paper_xy_gain_on_100_n_per_mm() {
        assert!((loop_gain(8e-3, 0.0, 100.0) - 0.8).abs() < EPS);
        assert!((loop_gain(8e-3, 0.8, 100.0) - 1.44).abs() < EPS);
    }

    fn run_scalar_loop(g: f64) -> f64 {
        (0..200).fold(1.0_f64, |x, _| x - g * x)
    }

    #[test]
    fn scalar_loop_converges_below_gain_two() {
        assert!(run_scalar_loop(1.44).abs() < 1e-12);
    }

    #[test]
    fn scalar_loop_diverges_above_gain_two() {
        assert!(run_scalar_loop(2.1).abs() > 1e6);
    }

    #[test]
    fn max_stable_stiffness_is_where_loop_gain_hits_two() {
        let k = max_stable_stiffness(8e-3, 0.8);
        assert!((k - 2.0 / (1.8 * 8e-3)).abs() < 1e-9);
        assert!((loop_gain(8e-3, 0.8, k) - 2.0).abs() < EPS);
    }
}
