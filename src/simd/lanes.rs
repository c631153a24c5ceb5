//! A number type that is either one road (`f64`) or a lane of `N` roads (`Lanes<N>`), so the
//! dynamics and the integrator are written once and serve `simulate` and ensembles alike.
//!
//! Lanes are `wide`'s explicit SIMD vectors (`f64x2`, `f64x4`, `f64x8`): the compiler's
//! auto-vectoriser did not reliably vectorise plain arrays through the closed-loop derivative
//! (measured in `benches/ensemble.rs`, see BENCHMARKS.md). Every operation is the same IEEE
//! operation per lane (no fused multiply-add, no cross-lane reduction), so a road's result
//! never depends on which lane or chunk it ran in.

use std::ops::{Add, Div, Mul, Neg, Sub};

pub use wide::{f64x2, f64x4, f64x8};

/// Work handed to [`Real::enter`]. A trait, not a closure, because its `run`
/// must be `#[inline(always)]` (a closure cannot be) to land inside the function compiled for
/// the instruction set.
pub trait Task {
    type Output;
    fn run(self) -> Self::Output;
}

pub trait Real:
    Copy
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    const LANES: usize;
    fn splat(v: f64) -> Self;
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The first `LANES` values of `s` (which must hold that many), lane `i` from `s[i]`.
    #[inline(always)]
    fn from_slice(s: &[f64]) -> Self {
        let s = &s[..Self::LANES];
        Self::from_fn(|i| s[i])
    }
    fn lane(&self, i: usize) -> f64;
    /// Every lane into `out[..LANES]`, lane i at `out[i]` (one store where the type has it).
    #[inline(always)]
    fn store(&self, out: &mut [f64]) {
        for (i, o) in out[..Self::LANES].iter_mut().enumerate() {
            *o = self.lane(i);
        }
    }
    /// |x| per lane.
    fn abs(self) -> Self;
    /// Per-lane maximum; a NaN in `self` is kept (so a diverged lane stays visibly NaN).
    fn max(self, o: Self) -> Self;
    /// Per-lane minimum; a NaN in `self` is kept.
    fn min(self, o: Self) -> Self;
    /// Clamps to `[-limit, limit]` per lane (`limit` may be infinite); NaN stays NaN.
    fn clamp_sym(self, limit: Self) -> Self;
    /// 1.0 where `|self| >= limit`, else 0.0, per lane.
    fn at_limit(self, limit: Self) -> Self;
    /// `yes` where `self >= o`, else `no`, per lane (false for NaN, as the scalar `>=`).
    fn ge_select(self, o: Self, yes: Self, no: Self) -> Self;
    /// `yes` where `self > o`, else `no`, per lane (false for NaN, as the scalar `>`).
    fn gt_select(self, o: Self, yes: Self, no: Self) -> Self;
    /// Runs `task` where this lane type's instruction set is enabled: the `#[inline(always)]`
    /// kernel inlined into its `run` is compiled for it (see [`crate::simd`]). The baseline types
    /// need nothing and just run it.
    #[inline(always)]
    fn enter<K: Task>(task: K) -> K::Output {
        task.run()
    }
}

#[inline(always)]
fn max_keep_nan(a: f64, b: f64) -> f64 {
    if a >= b || a.is_nan() {
        a
    } else {
        b
    }
}

impl Real for f64 {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(&self, _i: usize) -> f64 {
        *self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        max_keep_nan(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self <= o || self.is_nan() {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn clamp_sym(self, limit: Self) -> Self {
        clamp_keep_nan(self, limit)
    }
    #[inline(always)]
    fn at_limit(self, limit: Self) -> Self {
        if self.abs() >= limit {
            1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn ge_select(self, o: Self, yes: Self, no: Self) -> Self {
        if self >= o {
            yes
        } else {
            no
        }
    }
    #[inline(always)]
    fn gt_select(self, o: Self, yes: Self, no: Self) -> Self {
        if self > o {
            yes
        } else {
            no
        }
    }
}

#[inline(always)]
fn clamp_keep_nan(v: f64, limit: f64) -> f64 {
    if v > limit {
        limit
    } else if v < -limit {
        -limit
    } else {
        v
    }
}

macro_rules! wide_real {
    ($t:ty, $n:expr) => {
        impl Real for $t {
            const LANES: usize = $n;
            #[inline(always)]
            fn splat(v: f64) -> Self {
                <$t>::splat(v)
            }
            #[inline(always)]
            fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
                let a: [f64; $n] = std::array::from_fn(f);
                <$t>::from(a)
            }
            #[inline(always)]
            fn lane(&self, i: usize) -> f64 {
                self.as_array()[i]
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                (self.simd_ge(o) | self.is_nan()).bitselect(self, o)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                (self.simd_le(o) | self.is_nan()).bitselect(self, o)
            }
            #[inline(always)]
            fn clamp_sym(self, limit: Self) -> Self {
                // Comparisons are false for NaN, so a NaN passes through unchanged.
                let hi = self.simd_gt(limit);
                let lo = self.simd_lt(-limit);
                hi.bitselect(limit, lo.bitselect(-limit, self))
            }
            #[inline(always)]
            fn at_limit(self, limit: Self) -> Self {
                self.abs()
                    .simd_ge(limit)
                    .bitselect(<$t>::splat(1.0), <$t>::splat(0.0))
            }
            #[inline(always)]
            fn ge_select(self, o: Self, yes: Self, no: Self) -> Self {
                self.simd_ge(o).bitselect(yes, no)
            }
            #[inline(always)]
            fn gt_select(self, o: Self, yes: Self, no: Self) -> Self {
                self.simd_gt(o).bitselect(yes, no)
            }
        }
    };
}
wide_real!(wide::f64x2, 2);
wide_real!(wide::f64x4, 4);
wide_real!(wide::f64x8, 8);

/// Compensated (Neumaier) running sum, per lane (the comfort statistics and the vibration total
/// value sum with it): error independent of the number of terms to
/// first order. Neumaier's branch on `|s| >= |v|` is a select, so every lane takes its own.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneCompSum<T> {
    s: T,
    c: T,
}

impl<T: Real> LaneCompSum<T> {
    pub(crate) fn zero() -> Self {
        LaneCompSum {
            s: T::splat(0.0),
            c: T::splat(0.0),
        }
    }

    #[inline(always)]
    pub(crate) fn add(&mut self, v: T) {
        let t = self.s + v;
        let big_s = (self.s - t) + v;
        let big_v = (v - t) + self.s;
        self.c = self.c + self.s.abs().ge_select(v.abs(), big_s, big_v);
        self.s = t;
    }

    #[inline(always)]
    pub(crate) fn total(&self) -> T {
        self.s + self.c
    }

    pub(crate) fn value(&self, l: usize) -> f64 {
        self.total().lane(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_is_exact_where_a_plain_sum_is_not() {
        // Exact sums worked out by hand: 1e16 + 1 - 1e16 = 1 (a plain f64 sum gives 0), and
        // 0.1 added 10 times is 1 to the last bit (a plain sum gives 0.9999999999999999).
        let mut s = LaneCompSum::<f64>::zero();
        for v in [1e16, 1.0, -1e16] {
            s.add(v);
        }
        assert_eq!(s.total(), 1.0);
        assert_eq!(1e16 + 1.0 - 1e16, 0.0);
        let mut t = LaneCompSum::<f64>::zero();
        for _ in 0..10 {
            t.add(0.1);
        }
        assert_eq!(t.total(), 1.0);
        // Per lane, the lane form takes each lane's own branch: bit for bit the scalar sums.
        let data = |l: usize, k: usize| -> f64 {
            [1e16, 1.0, -1e16, 0.1, 3.0e-300, -7.5][(k + l) % 6] * (1.0 + l as f64)
        };
        let mut lane = LaneCompSum::<f64x4>::zero();
        let mut scalar = [LaneCompSum::<f64>::zero(); 4];
        for k in 0..600 {
            lane.add(f64x4::from_fn(|l| data(l, k)));
            for (l, sc) in scalar.iter_mut().enumerate() {
                sc.add(data(l, k));
            }
        }
        for (l, sc) in scalar.iter().enumerate() {
            assert_eq!(lane.value(l).to_bits(), sc.total().to_bits(), "lane {l}");
        }
    }

    #[test]
    fn lane_operations_follow_the_documented_scalar_rules() {
        // Against the rules in the trait's docs, per lane: max keeps a NaN, clamp_sym
        // lets NaN through and clamps to [-limit, limit], at_limit is |x| >= limit, and the
        // selects are false for NaN.
        let nan = f64::NAN;
        let x = f64x4::from([nan, 2.0, -3.0, 0.5]);
        // Called through the trait: wide's inherent methods of the same names differ for NaN.
        let m = Real::max(x, f64x4::splat(1.0));
        assert!(m.lane(0).is_nan());
        assert_eq!([m.lane(1), m.lane(2), m.lane(3)], [2.0, 1.0, 1.0]);
        // A NaN on either side comes out (the scalar `a >= b || a.is_nan()` picks b = NaN too).
        assert!(Real::max(nan, 1.0).is_nan() && Real::max(1.0, nan).is_nan());
        assert!(Real::max(f64x4::splat(1.0), x).lane(0).is_nan());
        let c = Real::clamp_sym(x, f64x4::splat(1.0));
        assert!(c.lane(0).is_nan());
        assert_eq!([c.lane(1), c.lane(2), c.lane(3)], [1.0, -1.0, 0.5]);
        let lim = Real::at_limit(x, f64x4::splat(2.0));
        assert_eq!(
            [lim.lane(0), lim.lane(1), lim.lane(2), lim.lane(3)],
            [0.0, 1.0, 1.0, 0.0]
        );
        let (yes, no) = (f64x4::splat(1.0), f64x4::splat(0.0));
        let ge = Real::ge_select(x, f64x4::splat(0.5), yes, no);
        let gt = Real::gt_select(x, f64x4::splat(0.5), yes, no);
        assert_eq!(
            [ge.lane(0), ge.lane(1), ge.lane(2), ge.lane(3)],
            [0.0, 1.0, 0.0, 1.0]
        );
        assert_eq!(
            [gt.lane(0), gt.lane(1), gt.lane(2), gt.lane(3)],
            [0.0, 1.0, 0.0, 0.0]
        );
        for (l, v) in [nan, 2.0, -3.0, 0.5].into_iter().enumerate() {
            assert_eq!(Real::at_limit(v, 2.0), lim.lane(l));
            assert_eq!(v.ge_select(0.5, 1.0, 0.0), ge.lane(l));
            assert_eq!(v.gt_select(0.5, 1.0, 0.0), gt.lane(l));
        }
        assert_eq!(<f64x8 as Real>::LANES, 8);
        assert_eq!(f64x2::from_fn(|i| i as f64 * 3.0).lane(1), 3.0);
    }
}
