//! A number type that is either one road (`f64`) or a lane of `N` roads (`Lanes<N>`), so the
//! dynamics and the integrator are written once and serve `simulate` and ensembles alike.
//!
//! Lanes are `wide`'s explicit SIMD vectors (`f64x2`, `f64x4`, `f64x8`): the compiler's
//! auto-vectoriser did not reliably vectorise plain arrays through the closed-loop derivative
//! (measured in `benches/ensemble.rs`, see BENCHMARKS.md). Every operation is the same IEEE
//! operation per lane (no fused multiply-add, no cross-lane reduction), so a road's result
//! never depends on which lane or chunk it ran in.

use std::ops::{Add, Mul, Neg, Sub};

pub use wide::{f64x2, f64x4, f64x8};

pub trait Real:
    Copy
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    const LANES: usize;
    fn splat(v: f64) -> Self;
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    fn lane(&self, i: usize) -> f64;
    /// |x| per lane.
    fn abs(self) -> Self;
    /// Per-lane maximum; a NaN in `self` is kept (so a diverged lane stays visibly NaN).
    fn max(self, o: Self) -> Self;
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
    fn enter<K: crate::simd::Task>(task: K) -> K::Output {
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
