//! A small dense solve for the simulation's generic `N x N` systems (nalgebra's LU needs
//! typenum bounds on generic sizes). Gaussian elimination with partial pivoting.

use nalgebra::{SMatrix, SVector};

/// x with a x = b, or `None` when a pivot is exactly zero or the result is not finite.
pub fn solve<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let mut m = *a;
    let mut x = *b;
    for k in 0..N {
        let p = (k..N).max_by(|&i, &j| m[(i, k)].abs().total_cmp(&m[(j, k)].abs()))?;
        if m[(p, k)] == 0.0 {
            return None;
        }
        m.swap_rows(k, p);
        x.swap_rows(k, p);
        for i in k + 1..N {
            let f = m[(i, k)] / m[(k, k)];
            for j in k..N {
                m[(i, j)] -= f * m[(k, j)];
            }
            x[i] -= f * x[k];
        }
    }
    for k in (0..N).rev() {
        let s: f64 = (k + 1..N).map(|j| m[(k, j)] * x[j]).sum();
        x[k] = (x[k] - s) / m[(k, k)];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    #[test]
    fn solves_with_pivoting() {
        let a = nalgebra::Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let b = nalgebra::Vector3::new(1.0, 2.0, 3.0);
        let x = super::solve(&a, &b).expect("regular");
        assert!((a * x - b).amax() < 1e-14);
        assert!(
            super::solve(
                &nalgebra::Matrix2::new(1.0, 2.0, 2.0, 4.0),
                &nalgebra::Vector2::new(1.0, 1.0)
            )
            .is_none()
        );
    }
}
