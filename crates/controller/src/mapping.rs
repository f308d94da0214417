//! Progressive extension of action dimension (eq. 13-16).
//!
//! Actions are row vectors. Reduction is a_rd = a·F with F ∈ ℝ^{m×l}; extension
//! is a = a_rd·pinv(F). Because F has full column rank, pinv(F)·F = I_l, so
//! reducing an extended action gives it back exactly (up to rounding).

use nalgebra::{DMatrix, DVector};

use crate::error::MappingError;

/// A linear map between an m-D action space and an l-D reduced one (m ≥ l ≥ 1).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionMapping {
    /// Reduction F, m×l.
    f: DMatrix<f64>,
    /// Extension, l×m; pinv(F) unless built by [`ActionMapping::then`].
    ext: DMatrix<f64>,
}

impl ActionMapping {
    /// Builds the mapping from F (m×l). Requires finite entries, m ≥ l ≥ 1 and
    /// full column rank l (singular values above max(m, l)·ε·σ_max, numpy's
    /// default); the extension is pinv(F) from the same SVD.
    pub fn new(f: DMatrix<f64>) -> Result<Self, MappingError> {
        let (m, l) = f.shape();
        if l == 0 || m < l {
            return Err(MappingError::Shape { rows: m, cols: l });
        }
        if f.iter().any(|v| !v.is_finite()) {
            return Err(MappingError::NonFinite);
        }
        let svd = f.clone().svd(true, true);
        let sigma_max = svd.singular_values.iter().copied().fold(0.0, f64::max);
        let tol = m.max(l) as f64 * f64::EPSILON * sigma_max;
        let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
        if rank < l {
            return Err(MappingError::RankDeficient { rank, cols: l });
        }
        let ext = svd
            .pseudo_inverse(tol)
            .expect("SVD was computed with U and V");
        Ok(Self { f, ext })
    }

    /// Builds F (m×l) from `row_major` entries (length m·l), then as [`Self::new`].
    pub fn from_rows(m: usize, l: usize, row_major: &[f64]) -> Result<Self, MappingError> {
        if row_major.len() != m * l {
            return Err(MappingError::DimMismatch {
                expected: m * l,
                got: row_major.len(),
            });
        }
        Self::new(DMatrix::from_row_slice(m, l, row_major))
    }

    /// Eq. 16: 6 → 3, averaging x with y and rx with ry with rz, keeping z.
    /// Its extension copies [Δp, Δz, Δo] into `[Δp, Δp, Δz, Δo, Δo, Δo]` exactly;
    /// `ActionMapping::new(paper().f().clone())` differs from it only by SVD
    /// rounding (~1e-16), so compare the two with a tolerance.
    pub fn paper() -> Self {
        let (h, t) = (1.0 / 2.0, 1.0 / 3.0);
        #[rustfmt::skip]
        let f = [
            h,   0.0, 0.0,
            h,   0.0, 0.0,
            0.0, 1.0, 0.0,
            0.0, 0.0, t,
            0.0, 0.0, t,
            0.0, 0.0, t,
        ];
        #[rustfmt::skip]
        let ext = [
            1.0, 1.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0, 1.0, 1.0,
        ];
        // Written out because SVD leaves ~1e-16 residue on these 0/1 entries and
        // extension should copy bit-exactly; a test checks it equals pinv(F).
        Self {
            f: DMatrix::from_row_slice(6, 3, &f),
            ext: DMatrix::from_row_slice(3, 6, &ext),
        }
    }

    /// The n-D identity mapping (no reduction).
    ///
    /// # Panics
    /// If `n == 0`: a mapping needs at least one dimension.
    pub fn identity(n: usize) -> Self {
        assert!(n >= 1, "ActionMapping::identity needs n >= 1");
        Self {
            f: DMatrix::identity(n, n),
            ext: DMatrix::identity(n, n),
        }
    }

    /// m, the full action dimension.
    pub fn full_dim(&self) -> usize {
        self.f.nrows()
    }

    /// l, the reduced action dimension.
    pub fn reduced_dim(&self) -> usize {
        self.f.ncols()
    }

    /// The reduction matrix F (m×l).
    pub fn f(&self) -> &DMatrix<f64> {
        &self.f
    }

    /// The extension matrix (l×m).
    pub fn extension(&self) -> &DMatrix<f64> {
        &self.ext
    }

    /// Eq. 14: a_rd = a·F, from length m to length l. Rejects wrong lengths and non-finite input.
    pub fn reduce(&self, a: &[f64]) -> Result<Vec<f64>, MappingError> {
        row_times(a, &self.f)
    }

    /// Eq. 15: a = a_rd·pinv(F), from length l to length m. Rejects wrong lengths and non-finite input.
    pub fn extend(&self, a_rd: &[f64]) -> Result<Vec<f64>, MappingError> {
        row_times(a_rd, &self.ext)
    }

    /// Chains stages l → m → n: `self` is F1 (m×l), `outer` is F2 (n×m).
    ///
    /// The result reduces with F2·F1 (n×l) and extends with pinv(F1)·pinv(F2),
    /// the sequential extension that staged training applies. For general F
    /// this can differ from pinv(F2·F1); both still satisfy ext·f = I_l.
    pub fn then(&self, outer: &ActionMapping) -> Result<ActionMapping, MappingError> {
        if outer.reduced_dim() != self.full_dim() {
            return Err(MappingError::DimMismatch {
                expected: self.full_dim(),
                got: outer.reduced_dim(),
            });
        }
        Ok(Self {
            f: &outer.f * &self.f,
            ext: &self.ext * &outer.ext,
        })
    }
}

fn row_times(row: &[f64], mat: &DMatrix<f64>) -> Result<Vec<f64>, MappingError> {
    if row.len() != mat.nrows() {
        return Err(MappingError::DimMismatch {
            expected: mat.nrows(),
            got: row.len(),
        });
    }
    if row.iter().any(|v| !v.is_finite()) {
        return Err(MappingError::NonFinite);
    }
    Ok(mat
        .tr_mul(&DVector::from_column_slice(row))
        .iter()
        .copied()
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::SplitMix64;

    fn assert_close(a: &[f64], b: &[f64], tol: f64) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= tol, "{a:?} vs {b:?}");
        }
    }

    fn random_mapping(rng: &mut SplitMix64, m: usize, l: usize) -> ActionMapping {
        ActionMapping::from_rows(m, l, &rng.vec(m * l, -1.0, 1.0)).expect("random F is full rank")
    }

    #[test]
    fn paper_f_matches_eq_16() {
        let f = ActionMapping::paper();
        assert_eq!((f.full_dim(), f.reduced_dim()), (6, 3));
        assert_eq!(
            (f.f()[(0, 0)], f.f()[(1, 0)], f.f()[(2, 1)]),
            (0.5, 0.5, 1.0)
        );
        for r in 3..6 {
            assert_eq!(f.f()[(r, 2)], 1.0 / 3.0);
        }
        assert_eq!(f.f().iter().filter(|&&v| v != 0.0).count(), 6);
    }

    #[test]
    fn paper_extension_is_exactly_the_slot_copy() {
        #[rustfmt::skip]
        let want = DMatrix::from_row_slice(3, 6, &[
            1.0, 1.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0, 1.0, 1.0,
        ]);
        assert_eq!(ActionMapping::paper().extension(), &want);
        assert_eq!(
            ActionMapping::paper().extend(&[0.3, -0.2, 0.7]).unwrap(),
            [0.3, 0.3, -0.2, 0.7, 0.7, 0.7]
        );
    }

    #[test]
    fn paper_extension_agrees_with_svd_pinv() {
        let svd = ActionMapping::new(ActionMapping::paper().f().clone()).unwrap();
        assert_close(
            svd.extension().as_slice(),
            ActionMapping::paper().extension().as_slice(),
            1e-12,
        );
    }

    #[test]
    fn paper_reduction_averages_the_grouped_actions() {
        let rd = ActionMapping::paper()
            .reduce(&[1.0, 3.0, 5.0, 2.0, 4.0, 6.0])
            .unwrap();
        assert_close(&rd, &[2.0, 5.0, 4.0], 1e-15);
    }

    #[test]
    fn extension_times_reduction_is_identity() {
        let mut rng = SplitMix64::new(7);
        for map in [
            ActionMapping::paper(),
            random_mapping(&mut rng, 6, 3),
            random_mapping(&mut rng, 5, 2),
        ] {
            let prod = map.extension() * map.f();
            assert_close(
                prod.as_slice(),
                DMatrix::<f64>::identity(map.reduced_dim(), map.reduced_dim()).as_slice(),
                1e-12,
            );
        }
    }

    #[test]
    fn reduce_after_extend_round_trips_random_actions() {
        let mut rng = SplitMix64::new(42);
        let maps = [
            ActionMapping::paper(),
            random_mapping(&mut rng, 6, 3),
            random_mapping(&mut rng, 6, 6),
        ];
        for map in &maps {
            for _ in 0..100 {
                let x = rng.vec(map.reduced_dim(), -1.0, 1.0);
                let back = map.reduce(&map.extend(&x).unwrap()).unwrap();
                assert_close(&back, &x, 1e-12);
            }
        }
    }

    #[test]
    fn identity_mapping_passes_actions_through() {
        let id = ActionMapping::identity(6);
        let a = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6];
        assert_eq!(id.reduce(&a).unwrap(), a);
        assert_eq!(id.extend(&a).unwrap(), a);
    }

    #[test]
    fn composing_with_identity_changes_nothing() {
        let paper = ActionMapping::paper();
        assert_eq!(paper.then(&ActionMapping::identity(6)).unwrap(), paper);
        assert_eq!(ActionMapping::identity(3).then(&paper).unwrap(), paper);
    }

    #[test]
    fn composed_mapping_equals_running_the_stages_in_turn() {
        let mut rng = SplitMix64::new(3);
        let (inner, outer) = (
            random_mapping(&mut rng, 4, 2),
            random_mapping(&mut rng, 6, 4),
        );
        let both = inner.then(&outer).unwrap();
        assert_eq!((both.full_dim(), both.reduced_dim()), (6, 2));
        let a = rng.vec(6, -1.0, 1.0);
        assert_close(
            &both.reduce(&a).unwrap(),
            &inner.reduce(&outer.reduce(&a).unwrap()).unwrap(),
            1e-12,
        );
        let x = rng.vec(2, -1.0, 1.0);
        assert_close(
            &both.extend(&x).unwrap(),
            &outer.extend(&inner.extend(&x).unwrap()).unwrap(),
            1e-12,
        );
        assert_close(&both.reduce(&both.extend(&x).unwrap()).unwrap(), &x, 1e-12);
    }

    #[test]
    fn sequential_extension_can_differ_from_pinv_of_product() {
        let inner = ActionMapping::from_rows(2, 1, &[1.0, 0.0]).unwrap();
        let outer = ActionMapping::from_rows(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]).unwrap();
        let both = inner.then(&outer).unwrap();
        assert_close(
            both.extension().as_slice(),
            &[2.0 / 3.0, -1.0 / 3.0, 1.0 / 3.0],
            1e-12,
        );
        let direct = ActionMapping::new(both.f().clone()).unwrap();
        assert_close(direct.extension().as_slice(), &[0.5, 0.0, 0.5], 1e-12);
        assert_close(
            &both.reduce(&both.extend(&[1.0]).unwrap()).unwrap(),
            &[1.0],
            1e-12,
        );
    }

    #[test]
    fn composing_mismatched_stages_is_rejected() {
        let err = ActionMapping::paper()
            .then(&ActionMapping::identity(5))
            .unwrap_err();
        assert_eq!(
            err,
            MappingError::DimMismatch {
                expected: 6,
                got: 5
            }
        );
    }

    #[test]
    fn rank_deficient_f_is_rejected() {
        let twins = ActionMapping::from_rows(3, 2, &[1.0, 2.0, 1.0, 2.0, 1.0, 2.0]);
        assert_eq!(
            twins.unwrap_err(),
            MappingError::RankDeficient { rank: 1, cols: 2 }
        );
        let zero = ActionMapping::new(DMatrix::zeros(4, 2));
        assert_eq!(
            zero.unwrap_err(),
            MappingError::RankDeficient { rank: 0, cols: 2 }
        );
    }

    #[test]
    fn nearly_dependent_columns_below_tolerance_are_rejected() {
        let e = 1e-17;
        let f = ActionMapping::from_rows(2, 2, &[1.0, 1.0, 1.0, 1.0 + e]);
        assert!(matches!(
            f,
            Err(MappingError::RankDeficient { rank: 1, cols: 2 })
        ));
    }

    #[test]
    fn bad_shapes_are_rejected() {
        assert_eq!(
            ActionMapping::new(DMatrix::zeros(2, 3)).unwrap_err(),
            MappingError::Shape { rows: 2, cols: 3 }
        );
        assert_eq!(
            ActionMapping::new(DMatrix::zeros(6, 0)).unwrap_err(),
            MappingError::Shape { rows: 6, cols: 0 }
        );
        let short = ActionMapping::from_rows(6, 3, &[1.0; 17]).unwrap_err();
        assert_eq!(
            short,
            MappingError::DimMismatch {
                expected: 18,
                got: 17
            }
        );
    }

    #[test]
    fn non_finite_f_is_rejected() {
        let f = ActionMapping::from_rows(2, 1, &[1.0, f64::NAN]);
        assert_eq!(f.unwrap_err(), MappingError::NonFinite);
    }

    #[test]
    fn wrong_length_or_non_finite_inputs_are_rejected() {
        let map = ActionMapping::paper();
        assert_eq!(
            map.reduce(&[0.0; 5]).unwrap_err(),
            MappingError::DimMismatch {
                expected: 6,
                got: 5
            }
        );
        assert_eq!(
            map.extend(&[0.0; 6]).unwrap_err(),
            MappingError::DimMismatch {
                expected: 3,
                got: 6
            }
        );
        assert_eq!(
            map.extend(&[0.0, f64::INFINITY, 0.0]).unwrap_err(),
            MappingError::NonFinite
        );
        assert_eq!(
            map.reduce(&[f64::NAN; 6]).unwrap_err(),
            MappingError::NonFinite
        );
    }

    #[test]
    #[should_panic(expected = "n >= 1")]
    fn zero_dimensional_identity_panics() {
        let _ = ActionMapping::identity(0);
    }
}
