//! A lane group's user linear laws padded to one shape, and their evaluation at a padded
//! order (the kernel's part of [`crate::controller::lti`]).

use super::{CTRL, N_CTRL, N_STATE};
use crate::controller::lti::{Lti, Measurement};
use crate::controller::LtiOutputs;
use crate::simd::Real;

/// The user's linear laws of a lane group, padded to one shape: the union of the lanes'
/// measurements (those without an acceleration first), the largest order, and zeros where a
/// lane's law has no entry (a lane without an LTI law has all-zero matrices, so its `xc`
/// stays exactly 0 and it gets no force from here). Matrices row-major, one value per lane.
#[derive(Debug, Clone)]
pub(super) struct LtiLanes<T> {
    pub(super) order: usize,
    /// The order rounded up to 8, 16 or 24: the matrices are padded with zeros to it, so
    /// the kernel's loops have a compile-time length and keep their accumulators in
    /// registers (a zero entry times a zero padding state adds an exact 0).
    pub(super) stride: usize,
    pub(super) meas: Vec<Measurement>,
    /// Measurements before this index are free of the forces; the rest are accelerations.
    pub(super) n_direct: usize,
    pub(super) a: Vec<T>,
    pub(super) b: Vec<T>,
    /// Corner-force outputs (4 x order, 4 x n_direct), for lanes with `outputs = forces`.
    pub(super) c_force: Vec<T>,
    pub(super) d_force: Vec<T>,
    /// Modal outputs (3 x order, 3 x n_direct), for lanes with `outputs = modes`.
    pub(super) c_mode: Vec<T>,
    pub(super) d_mode: Vec<T>,
    pub(super) has_force: bool,
    pub(super) has_mode: bool,
}

/// Upper bound on the measurements a law can name (each at most once).
pub(super) const MAX_MEAS: usize = 39;

impl<T: Real> LtiLanes<T> {
    pub(super) fn new(laws: &[Option<&Lti>]) -> Self {
        let mut meas: Vec<Measurement> = Vec::new();
        for l in laws.iter().flatten() {
            for m in &l.measurements {
                if !meas.contains(m) {
                    meas.push(*m);
                }
            }
        }
        // Stable: the direct measurements keep their order, accelerations go last.
        meas.sort_by_key(|m| m.is_acceleration());
        let n_direct = meas.iter().filter(|m| !m.is_acceleration()).count();
        let order = laws.iter().flatten().map(|l| l.order).max().unwrap_or(0);
        let stride = match order {
            0 => 0,
            // Orders 1-4 run padded to 8 (~7 % slower than a stride of 4, measured:
            // BENCHMARKS.md), one copy of the march fewer to compile; 16 pays for itself
            // (24 costs an order-16 law ~26 % more).
            1..=8 => 8,
            9..=16 => 16,
            _ => N_CTRL,
        };
        let ny = meas.len();
        // Column of lane l's own measurement k in the union, per lane.
        let col = |l: &Lti, m: &Measurement| l.measurements.iter().position(|x| x == m);
        let entry = |f: &dyn Fn(&Lti) -> f64| {
            T::from_fn(|lane| laws.get(lane).copied().flatten().map_or(0.0, f))
        };
        // Column-major: the kernel adds one column at a time into independent accumulators.
        let mut a = Vec::with_capacity(stride * stride);
        for j in 0..stride {
            for i in 0..stride {
                a.push(entry(&|l| {
                    if i < l.order && j < l.order {
                        l.a[i * l.order + j]
                    } else {
                        0.0
                    }
                }));
            }
        }
        let mut b = Vec::with_capacity(stride * ny);
        for m in &meas {
            for i in 0..stride {
                b.push(entry(&|l| match col(l, m) {
                    Some(k) if i < l.order => l.b[i * l.n_measurements() + k],
                    _ => 0.0,
                }));
            }
        }
        let out = |kind: LtiOutputs, rows: usize| {
            let mut c = Vec::with_capacity(rows * stride);
            for j in 0..stride {
                for r in 0..rows {
                    c.push(entry(&|l| {
                        if l.outputs == kind && j < l.order {
                            l.c[r * l.order + j]
                        } else {
                            0.0
                        }
                    }));
                }
            }
            let mut d = Vec::with_capacity(rows * n_direct);
            for m in &meas[..n_direct] {
                for r in 0..rows {
                    d.push(entry(&|l| match col(l, m) {
                        Some(k) if l.outputs == kind => l.d[r * l.n_measurements() + k],
                        _ => 0.0,
                    }));
                }
            }
            (c, d)
        };
        let (c_force, d_force) = out(LtiOutputs::Forces, 4);
        let (c_mode, d_mode) = out(LtiOutputs::Modes, 3);
        LtiLanes {
            order,
            stride,
            meas,
            n_direct,
            a,
            b,
            c_force,
            d_force,
            c_mode,
            d_mode,
            has_force: laws
                .iter()
                .flatten()
                .any(|l| l.outputs == LtiOutputs::Forces),
            has_mode: laws
                .iter()
                .flatten()
                .any(|l| l.outputs == LtiOutputs::Modes),
        }
    }

    /// `C xc + D y` for `R` outputs, from column-major `c` (R x order) and `d` (R x n_direct).
    #[inline(always)]
    pub(super) fn output<const R: usize>(&self, c: &[T], d: &[T], xc: &[T], y: &[T]) -> [T; R] {
        let mut acc = [T::splat(0.0); R];
        for (cj, xj) in c.chunks_exact(R).zip(xc) {
            for r in 0..R {
                acc[r] = acc[r] + cj[r] * *xj;
            }
        }
        for (dk, yk) in d.chunks_exact(R).zip(y) {
            for r in 0..R {
                acc[r] = acc[r] + dk[r] * *yk;
            }
        }
        acc
    }

    /// `dxc = A xc + B y` (the direct measurements) for a padded order `N`, into `dx`.
    #[inline(always)]
    pub(super) fn states<const N: usize>(&self, xc: &[T; N], y: &[T], dx: &mut [T; N_STATE]) {
        if N == 0 {
            return; // a static gain: no states (and no zero-length chunks)
        }
        let mut acc = [T::splat(0.0); N];
        for (aj, xj) in self.a.chunks_exact(N).zip(xc) {
            for i in 0..N {
                acc[i] = acc[i] + aj[i] * *xj;
            }
        }
        for (bk, yk) in self.b.chunks_exact(N).zip(y) {
            for i in 0..N {
                acc[i] = acc[i] + bk[i] * *yk;
            }
        }
        dx[CTRL..CTRL + self.order].copy_from_slice(&acc[..self.order]);
    }

    /// The law's outputs and state derivative for a padded order `N`.
    #[inline(always)]
    pub(super) fn eval<const N: usize>(
        &self,
        x: &[T; N_STATE],
        y: &[T],
        dx: &mut [T; N_STATE],
        modes: &mut [T; 3],
        forces: &mut [T; 4],
    ) {
        // States past the law's order are never integrated: exactly 0.
        let xc: [T; N] = std::array::from_fn(|i| x[CTRL + i]);
        if self.has_mode {
            *modes = self.output::<3>(&self.c_mode, &self.d_mode, &xc, y);
        }
        if self.has_force {
            *forces = self.output::<4>(&self.c_force, &self.d_force, &xc, y);
        }
        self.states::<N>(&xc, y, dx);
    }

    /// `out += M v` for column-major `m` (out.len() rows, one column per entry of `v`).
    #[inline(always)]
    pub(super) fn add_columns(out: &mut [T], m: &[T], v: &[T]) {
        let n = out.len();
        if n == 0 {
            return;
        }
        for (mj, vj) in m.chunks_exact(n).zip(v) {
            for (o, a) in out.iter_mut().zip(mj) {
                *o = *o + *a * *vj;
            }
        }
    }
}
