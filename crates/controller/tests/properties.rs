//! Property tests of the pure maths: the action mappings (eq. 14–16) and the compliance law
//! (eq. 10–11) over random matrices, actions and wrenches.

use nalgebra::DMatrix;
use pead_controller::{ActionMapping, Vec6, clamp_action, compliance_correction, compliance_gains};
use proptest::prelude::*;

/// A random m×l matrix (1 ≤ l ≤ m ≤ 6) that `ActionMapping` accepts, entries in [−2, 2].
fn mapping() -> impl Strategy<Value = ActionMapping> {
    (1usize..=6)
        .prop_flat_map(|m| (Just(m), 1usize..=m))
        .prop_flat_map(|(m, l)| (Just(m), Just(l), prop::collection::vec(-2.0f64..2.0, m * l)))
        .prop_filter_map("rank deficient", |(m, l, v)| {
            ActionMapping::from_rows(m, l, &v).ok()
        })
}

fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    a.shape() == b.shape() && (a - b).amax() <= tol * (1.0 + b.amax())
}

fn vec6(range: std::ops::Range<f64>) -> impl Strategy<Value = Vec6> {
    prop::array::uniform6(range)
}

proptest! {
    #[test]
    fn reduce_after_extend_is_the_identity(map in mapping(), seed in prop::collection::vec(-1.0f64..1.0, 6)) {
        let a_rd = &seed[..map.reduced_dim()];
        let back = map.reduce(&map.extend(a_rd).unwrap()).unwrap();
        for (x, y) in back.iter().zip(a_rd) {
            prop_assert!((x - y).abs() <= 1e-6 * (1.0 + y.abs()), "{back:?} vs {a_rd:?}");
        }
    }

    #[test]
    fn the_extension_is_the_moore_penrose_pseudo_inverse(map in mapping()) {
        let (f, p) = (map.f(), map.extension());
        let tol = 1e-6;
        prop_assert!(close(&(p * f), &DMatrix::identity(map.reduced_dim(), map.reduced_dim()), tol));
        prop_assert!(close(&(f * p * f), f, tol));
        prop_assert!(close(&(p * f * p), p, tol));
        let fp = f * p;
        prop_assert!(close(&fp, &fp.transpose(), tol));
    }

    #[test]
    fn chained_mappings_still_invert_on_the_reduced_side(inner in mapping(), extra in 0usize..=3) {
        let m = inner.full_dim();
        // The identity padded with zero rows: an n×m selection of full column rank.
        let n = (m + extra).min(6);
        let rows: Vec<f64> = (0..n).flat_map(|i| (0..m).map(move |j| f64::from(u8::from(i == j)))).collect();
        let outer = ActionMapping::from_rows(n, m, &rows).unwrap();
        let chain = inner.then(&outer).unwrap();
        let l = inner.reduced_dim();
        prop_assert!(close(&(chain.extension() * chain.f()), &DMatrix::identity(l, l), 1e-6));
    }

    #[test]
    fn mappings_reject_wrong_lengths_and_non_finite_input(map in mapping(), bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY])) {
        let mut a_rd = vec![0.0; map.reduced_dim()];
        prop_assert!(map.extend(&a_rd[1..]).is_err());
        a_rd[0] = bad;
        prop_assert!(map.extend(&a_rd).is_err());
        prop_assert!(map.reduce(&vec![bad; map.full_dim()]).is_err());
    }

    #[test]
    fn clipped_gains_stay_within_the_action_bounds(
        k_hat in vec6(1e-6..1e-1),
        action in vec6(-1e3..1e3),
        wrench in vec6(-1e3..1e3),
        f_ref in vec6(-10.0..10.0),
    ) {
        let (lb, ub) = (-0.8, 0.8);
        let direction = [1.0, -1.0, 1.0, 1.0, -1.0, 1.0];
        let gains = compliance_gains(&k_hat, &clamp_action(&action, lb, ub));
        let pc = compliance_correction(&gains, &direction, &wrench, &f_ref);
        for i in 0..6 {
            prop_assert!(gains[i] >= (1.0 + lb) * k_hat[i] * (1.0 - 1e-12));
            prop_assert!(gains[i] <= (1.0 + ub) * k_hat[i] * (1.0 + 1e-12));
            let limit = (1.0 + ub) * k_hat[i] * (wrench[i] - f_ref[i]).abs();
            prop_assert!(pc[i].abs() <= limit * (1.0 + 1e-12), "axis {i}: {} > {limit}", pc[i]);
            // A = diag(direction): the correction moves along the force error times its sign.
            prop_assert!(pc[i] * direction[i] * (wrench[i] - f_ref[i]) >= 0.0);
        }
    }
}
