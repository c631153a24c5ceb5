//! The direct path of the stationary start: the loop in Hessenberg form, one O(n^2)
//! elimination per road line (for loops whose modal form is too ill-conditioned).

use super::{C, N_ROAD};
use nalgebra::DMatrix;

/// `A = Q H Q^T` with `H` upper Hessenberg and `Q` orthogonal, and `Q^T B`: the resolvent of
/// every line is then `Q (i w I - H)^-1 Q^T B`.
#[derive(Debug, Clone)]
pub(super) struct HessenbergForm {
    pub(super) q: DMatrix<f64>,
    /// `H`, row-major n x n.
    pub(super) h: Vec<f64>,
    /// `Q^T B`, row-major n x 8 (height columns, then rate columns).
    pub(super) qb: Vec<f64>,
}

impl HessenbergForm {
    pub(super) fn new(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Self {
        let (q, h) = nalgebra::linalg::Hessenberg::new(a.clone()).unpack();
        let n = a.nrows();
        let qb = q.transpose() * b;
        HessenbergForm {
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            qb: (0..n * N_ROAD)
                .map(|k| qb[(k / N_ROAD, k % N_ROAD)])
                .collect(),
            q,
        }
    }

    /// Adds `(i w I - H)^-1 Q^T B u` for the line of corner heights `h` (rates `i w h`) to
    /// `acc`, by Gaussian elimination with partial pivoting, which on a Hessenberg matrix
    /// only ever chooses between a row and the one below it. `m` and `y` are scratch.
    /// Returns false if the matrix is singular (an eigenvalue at `i w`).
    pub(super) fn add_line(
        &self,
        omega: f64,
        h: &[C; 4],
        m: &mut Vec<C>,
        y: &mut Vec<C>,
        acc: &mut [C],
    ) -> bool {
        let n = self.q.nrows();
        let jw = C::new(0.0, omega);
        m.clear();
        m.extend(self.h.iter().map(|&v| C::new(-v, 0.0)));
        for i in 0..n {
            m[i * n + i] += jw;
        }
        y.clear();
        y.extend((0..n).map(|i| {
            let row = &self.qb[i * N_ROAD..(i + 1) * N_ROAD];
            (0..4).fold(C::new(0.0, 0.0), |s, c| {
                s + (row[c] + jw * row[4 + c]) * h[c]
            })
        }));
        for k in 0..n.saturating_sub(1) {
            if m[(k + 1) * n + k].norm_sqr() > m[k * n + k].norm_sqr() {
                for j in k..n {
                    m.swap(k * n + j, (k + 1) * n + j);
                }
                y.swap(k, k + 1);
            }
            let piv = m[k * n + k];
            if piv == C::new(0.0, 0.0) {
                return false;
            }
            let f = m[(k + 1) * n + k] / piv;
            for j in k + 1..n {
                let u = m[k * n + j];
                m[(k + 1) * n + j] -= f * u;
            }
            let yk = y[k];
            y[k + 1] -= f * yk;
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for j in i + 1..n {
                s -= m[i * n + j] * y[j];
            }
            let d = m[i * n + i];
            if d == C::new(0.0, 0.0) {
                return false;
            }
            y[i] = s / d;
        }
        for (a, &v) in acc.iter_mut().zip(y.iter()) {
            *a += v;
        }
        true
    }
}
