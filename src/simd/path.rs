//! Runtime choice of the SIMD instruction set the ensemble kernel runs on, so one portable
//! build (no `target-cpu`) runs the widest kernel the CPU has.
//!
//! Three paths, chosen once per process by [`chosen`] (the widest the CPU has, or the one the
//! environment variable `DAMPERX_SIMD=sse2|avx2|avx512` forces):
//! - `sse2`: the x86-64 baseline; the ensemble kernel runs one road at a time (plain `f64`),
//!   the kernel every path has for a single road. Its smaller loops (the stationary start's
//!   sums) run on `wide`'s `f64x2`. On other architectures this is `wide`'s portable code,
//!   with lanes of 4 (`f64x4`) for the kernel.
//! - `avx2`: lanes of 4 are a [`Pack`] of one 256-bit AVX register, the kernel compiled with
//!   `avx,avx2` enabled inside [`Real::enter`].
//! - `avx512`: lanes of 8 are one 512-bit AVX-512F register (lanes of 4 as on `avx2`).
//!
//! Each path has one kernel, of one register's width: a batch asking for more lanes than the
//! path has runs on the path's widest (`lanes = 8` is four lanes on `avx2`, one on `sse2`), and
//! one asking for 2 runs one road at a time. Lanes of 1 (plain `f64`) are the same code on
//! every path: every kernel is one more full copy to compile (`BENCHMARKS.md`).
//!
//! Bit-identity across paths: every lane operation is the same correctly rounded IEEE
//! operation (add, sub, mul; sign flips and |x| as bit masks; selects by ordered compares), and
//! Rust never contracts `a * b + c` into a fused multiply-add, so no path has an FMA another
//! lacks; FMA is not even enabled. `tests/simd.rs` runs every path the machine has.
//!
//! Safety contract of [`Pack`]: its operations execute AVX/AVX-512 instructions, so a `Pack`
//! may only be created on a CPU that has them. The engine creates them only in
//! [`crate::ensemble`] after [`Simd::supported`] said yes; the type is not public API.

use std::cell::Cell;
use std::sync::OnceLock;

use super::lanes::{Real, Task};
use crate::error::{Error, Result};

/// Name of the environment variable that forces a path.
pub const SIMD_ENV: &str = "DAMPERX_SIMD";

/// An instruction-set path of the ensemble kernel, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Simd {
    Sse2,
    Avx2,
    Avx512,
}

impl Simd {
    /// Every path, narrowest first.
    pub const ALL: [Simd; 3] = [Simd::Sse2, Simd::Avx2, Simd::Avx512];

    /// The name `DAMPERX_SIMD` takes and `build_info()` reports.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Sse2 => "sse2",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// Parses a path name; `parameter` names the source in the error.
    pub fn from_name(parameter: &str, name: &str) -> Result<Self> {
        Simd::ALL
            .into_iter()
            .find(|s| s.name() == name.trim().to_ascii_lowercase())
            .ok_or_else(|| {
                Error::invalid(
                    parameter,
                    format!("{name:?}"),
                    format!("sse2, avx2 or avx512 (this CPU has {})", supported_names()),
                )
            })
    }

    /// Whether this CPU can run the path.
    pub fn supported(self) -> bool {
        match self {
            Simd::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest path this CPU has.
    pub fn best() -> Self {
        *Simd::ALL
            .iter()
            .rev()
            .find(|s| s.supported())
            .unwrap_or(&Simd::Sse2)
    }

    /// Every path this CPU has, narrowest first.
    pub fn all_supported() -> Vec<Simd> {
        Simd::ALL.into_iter().filter(|s| s.supported()).collect()
    }

    /// Roads per SIMD vector on this path: its one kernel's width (a batch asking for more
    /// lanes runs groups of this many).
    pub fn default_lanes(self) -> usize {
        match self {
            Simd::Sse2 => 1,
            Simd::Avx2 => 4,
            Simd::Avx512 => 8,
        }
    }
}

fn supported_names() -> String {
    Simd::all_supported()
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The path of this process: `DAMPERX_SIMD` if set (an error if it names no path or one this
/// CPU lacks), else [`Simd::best`]. Read once.
pub fn chosen() -> Result<Simd> {
    static CHOSEN: OnceLock<Result<Simd>> = OnceLock::new();
    CHOSEN
        .get_or_init(|| match std::env::var(SIMD_ENV) {
            Ok(v) if !v.trim().is_empty() => checked(SIMD_ENV, Simd::from_name(SIMD_ENV, &v)?),
            _ => Ok(Simd::best()),
        })
        .clone()
}

fn checked(parameter: &str, s: Simd) -> Result<Simd> {
    if s.supported() {
        Ok(s)
    } else {
        Err(Error::invalid(
            parameter,
            s.name(),
            format!("a path this CPU has: {}", supported_names()),
        ))
    }
}

thread_local! {
    static FORCED: Cell<Option<Simd>> = const { Cell::new(None) };
}

/// The path batches started on this thread run: the one [`with_simd`] forces, else [`chosen`].
pub fn active() -> Result<Simd> {
    match FORCED.with(|f| f.get()) {
        Some(s) => Ok(s),
        None => chosen(),
    }
}

/// [`active`], or the SSE2 baseline where it errs (a `DAMPERX_SIMD` naming no path this CPU
/// has): for work that needs some path and whose errors the batch reports elsewhere.
pub fn active_or_baseline() -> Simd {
    active().unwrap_or(Simd::Sse2)
}

/// Runs `f` with batches started on this thread forced onto path `s` (an error if the CPU
/// lacks it). The batch resolves its path once on the calling thread, so its rayon workers
/// follow.
pub fn with_simd<R>(s: Simd, f: impl FnOnce() -> R) -> Result<R> {
    let s = checked("simd", s)?;
    let before = FORCED.with(|c| c.replace(Some(s)));
    struct Restore(Option<Simd>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(before);
    Ok(f())
}

/// Runs `task` in a function compiled for path `s` (which must be one this CPU has, as
/// [`active`] returns): plain `f64` loops in its `#[inline(always)]` `run` are then
/// auto-vectorised for `s`'s registers. IEEE operations, never contracted, so the result is
/// the same on every path.
pub fn run_on<K: Task>(s: Simd, task: K) -> K::Output {
    match s {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `s` is supported (the caller's contract, checked by `active`/`with_simd`).
        Simd::Avx512 if s.supported() => unsafe { x86::in_avx512(task) },
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 if s.supported() => unsafe { x86::in_avx2(task) },
        _ => task.run(),
    }
}

/// Work written once over lane types: [`on_lanes`] runs it on the path's one vector type,
/// compiled for the path's instruction set.
pub trait LaneTask {
    type Output;
    /// The work on lanes `T`; its impl should be `#[inline(always)]` so that it lands inside
    /// the function compiled for the instruction set.
    fn run<T: Real>(self) -> Self::Output;
}

/// [`LaneTask`] as the [`Task`] of one lane type.
struct OnLanes<T, K>(K, std::marker::PhantomData<T>);

impl<T: Real, K: LaneTask> Task for OnLanes<T, K> {
    type Output = K::Output;
    #[inline(always)]
    fn run(self) -> K::Output {
        self.0.run::<T>()
    }
}

/// Runs `task` on path `s`'s vector type (`f64x2` on SSE2, four lanes of AVX2, eight of
/// AVX-512) where that path is supported, else on the SSE2 baseline.
pub fn on_lanes<K: LaneTask>(s: Simd, task: K) -> K::Output {
    use std::marker::PhantomData as P;
    match s {
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 if s.supported() => Avx512x8::enter(OnLanes::<Avx512x8, K>(task, P)),
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 if s.supported() => Avx2x4::enter(OnLanes::<Avx2x4, K>(task, P)),
        _ => super::lanes::f64x2::enter(OnLanes::<super::lanes::f64x2, K>(task, P)),
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{Avx2x4, Avx512x8};

/// Lanes built from AVX and AVX-512 registers.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    use super::Task;
    use crate::simd::lanes::Real;

    /// One SIMD register of `W` doubles and the operations the lanes need. Every `unsafe fn`
    /// needs the register's instruction set on the running CPU.
    pub trait Reg: Copy + Send + Sync + 'static {
        const W: usize;
        unsafe fn splat(v: f64) -> Self;
        /// Loads `W` values from `a[0..W]`.
        unsafe fn load(a: *const f64) -> Self;
        unsafe fn store(self, a: *mut f64);
        unsafe fn add(self, o: Self) -> Self;
        unsafe fn sub(self, o: Self) -> Self;
        unsafe fn mul(self, o: Self) -> Self;
        unsafe fn div(self, o: Self) -> Self;
        unsafe fn xor(self, o: Self) -> Self;
        unsafe fn and(self, o: Self) -> Self;
        /// `yes` where `a >= b`, else `no` (ordered: false for NaN).
        unsafe fn select_ge(a: Self, b: Self, yes: Self, no: Self) -> Self;
        /// `yes` where `a > b`, else `no` (ordered).
        unsafe fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self;
        /// `yes` where `a < b`, else `no` (ordered).
        unsafe fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self;
        /// `yes` where `a >= b` or `a` is NaN, else `no`.
        unsafe fn select_ge_or_nan(a: Self, b: Self, yes: Self, no: Self) -> Self;
        /// Runs `f` in a function compiled with this register's instruction set, so the
        /// `#[inline(always)]` kernel inlined into it runs on these registers.
        unsafe fn enter<K: Task>(task: K) -> K::Output;
    }

    // Each instruction set's entry in a module of its own: rustc places a generic function's
    // copies in the codegen unit of the module that defines it, and the whole kernel is
    // inlined into these entries, so two modules let the AVX2 and AVX-512 kernels (and the
    // plain `f64` one, in the march's module) compile on different cores.
    pub(super) use avx2::in_avx2;
    pub(super) use avx512::in_avx512;

    mod avx2 {
        use super::Task;
        #[target_feature(enable = "avx,avx2")]
        pub(crate) unsafe fn in_avx2<K: Task>(task: K) -> K::Output {
            task.run()
        }
    }

    mod avx512 {
        use super::Task;
        #[target_feature(enable = "avx,avx2,avx512f")]
        pub(crate) unsafe fn in_avx512<K: Task>(task: K) -> K::Output {
            task.run()
        }
    }

    impl Reg for __m256d {
        const W: usize = 4;
        #[inline(always)]
        unsafe fn splat(v: f64) -> Self {
            _mm256_set1_pd(v)
        }
        #[inline(always)]
        unsafe fn load(a: *const f64) -> Self {
            _mm256_loadu_pd(a)
        }
        #[inline(always)]
        unsafe fn store(self, a: *mut f64) {
            _mm256_storeu_pd(a, self)
        }
        #[inline(always)]
        unsafe fn add(self, o: Self) -> Self {
            _mm256_add_pd(self, o)
        }
        #[inline(always)]
        unsafe fn sub(self, o: Self) -> Self {
            _mm256_sub_pd(self, o)
        }
        #[inline(always)]
        unsafe fn mul(self, o: Self) -> Self {
            _mm256_mul_pd(self, o)
        }
        #[inline(always)]
        unsafe fn div(self, o: Self) -> Self {
            _mm256_div_pd(self, o)
        }
        #[inline(always)]
        unsafe fn xor(self, o: Self) -> Self {
            _mm256_xor_pd(self, o)
        }
        #[inline(always)]
        unsafe fn and(self, o: Self) -> Self {
            _mm256_and_pd(self, o)
        }
        #[inline(always)]
        unsafe fn select_ge(a: Self, b: Self, yes: Self, no: Self) -> Self {
            _mm256_blendv_pd(no, yes, _mm256_cmp_pd::<_CMP_GE_OQ>(a, b))
        }
        #[inline(always)]
        unsafe fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self {
            _mm256_blendv_pd(no, yes, _mm256_cmp_pd::<_CMP_GT_OQ>(a, b))
        }
        #[inline(always)]
        unsafe fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self {
            _mm256_blendv_pd(no, yes, _mm256_cmp_pd::<_CMP_LT_OQ>(a, b))
        }
        #[inline(always)]
        unsafe fn select_ge_or_nan(a: Self, b: Self, yes: Self, no: Self) -> Self {
            let m = _mm256_or_pd(
                _mm256_cmp_pd::<_CMP_GE_OQ>(a, b),
                _mm256_cmp_pd::<_CMP_UNORD_Q>(a, a),
            );
            _mm256_blendv_pd(no, yes, m)
        }
        #[inline(always)]
        unsafe fn enter<K: Task>(task: K) -> K::Output {
            in_avx2(task)
        }
    }

    impl Reg for __m512d {
        const W: usize = 8;
        #[inline(always)]
        unsafe fn splat(v: f64) -> Self {
            _mm512_set1_pd(v)
        }
        #[inline(always)]
        unsafe fn load(a: *const f64) -> Self {
            _mm512_loadu_pd(a)
        }
        #[inline(always)]
        unsafe fn store(self, a: *mut f64) {
            _mm512_storeu_pd(a, self)
        }
        #[inline(always)]
        unsafe fn add(self, o: Self) -> Self {
            _mm512_add_pd(self, o)
        }
        #[inline(always)]
        unsafe fn sub(self, o: Self) -> Self {
            _mm512_sub_pd(self, o)
        }
        #[inline(always)]
        unsafe fn mul(self, o: Self) -> Self {
            _mm512_mul_pd(self, o)
        }
        #[inline(always)]
        unsafe fn div(self, o: Self) -> Self {
            _mm512_div_pd(self, o)
        }
        // AVX-512F has the bitwise operations on integer registers only (the _pd forms are
        // AVX-512DQ); the casts are free.
        #[inline(always)]
        unsafe fn xor(self, o: Self) -> Self {
            _mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(self),
                _mm512_castpd_si512(o),
            ))
        }
        #[inline(always)]
        unsafe fn and(self, o: Self) -> Self {
            _mm512_castsi512_pd(_mm512_and_si512(
                _mm512_castpd_si512(self),
                _mm512_castpd_si512(o),
            ))
        }
        #[inline(always)]
        unsafe fn select_ge(a: Self, b: Self, yes: Self, no: Self) -> Self {
            _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_GE_OQ>(a, b), no, yes)
        }
        #[inline(always)]
        unsafe fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self {
            _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b), no, yes)
        }
        #[inline(always)]
        unsafe fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self {
            _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b), no, yes)
        }
        #[inline(always)]
        unsafe fn select_ge_or_nan(a: Self, b: Self, yes: Self, no: Self) -> Self {
            let m =
                _mm512_cmp_pd_mask::<_CMP_GE_OQ>(a, b) | _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(a, a);
            _mm512_mask_blend_pd(m, no, yes)
        }
        #[inline(always)]
        unsafe fn enter<K: Task>(task: K) -> K::Output {
            in_avx512(task)
        }
    }

    /// `K` registers of `R` as one lane of `K * R::W` roads. See the module's safety contract.
    #[derive(Clone, Copy)]
    pub struct Pack<R, const K: usize>([R; K]);

    /// Lanes of the `avx2` path (4 and 8 roads) and of the `avx512` path (8 roads).
    pub type Avx2x4 = Pack<__m256d, 1>;
    pub type Avx512x8 = Pack<__m512d, 1>;

    impl<R: Reg, const K: usize> Pack<R, K> {
        // Plain loops, not `array::from_fn`: its out-of-line helper would leave the register
        // operations outside the function compiled for them.
        #[inline(always)]
        fn map2(self, o: Self, f: impl Fn(R, R) -> R) -> Self {
            let mut out = self;
            for i in 0..K {
                out.0[i] = f(self.0[i], o.0[i]);
            }
            out
        }
        #[inline(always)]
        fn map4(a: Self, b: Self, c: Self, d: Self, f: impl Fn(R, R, R, R) -> R) -> Self {
            let mut out = a;
            for i in 0..K {
                out.0[i] = f(a.0[i], b.0[i], c.0[i], d.0[i]);
            }
            out
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 8] {
            let mut a = [0.0; 8];
            for i in 0..K {
                // SAFETY: K * W <= 8 (Real::LANES); the register exists (module contract).
                unsafe { self.0[i].store(a.as_mut_ptr().add(i * R::W)) }
            }
            a
        }
    }

    impl<R: Reg, const K: usize> std::fmt::Debug for Pack<R, K> {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.debug_list()
                .entries(&self.to_array()[..K * R::W])
                .finish()
        }
    }

    // SAFETY (every block below): the module contract, a Pack exists only where R's
    // instruction set does.
    impl<R: Reg, const K: usize> Add for Pack<R, K> {
        type Output = Self;
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            self.map2(o, |a, b| unsafe { a.add(b) })
        }
    }
    impl<R: Reg, const K: usize> Sub for Pack<R, K> {
        type Output = Self;
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            self.map2(o, |a, b| unsafe { a.sub(b) })
        }
    }
    impl<R: Reg, const K: usize> Mul for Pack<R, K> {
        type Output = Self;
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            self.map2(o, |a, b| unsafe { a.mul(b) })
        }
    }
    impl<R: Reg, const K: usize> Div for Pack<R, K> {
        type Output = Self;
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            self.map2(o, |a, b| unsafe { a.div(b) })
        }
    }
    impl<R: Reg, const K: usize> Neg for Pack<R, K> {
        type Output = Self;
        /// Flips the sign bit (as scalar `-x`, so `-0.0` and NaN signs match).
        #[inline(always)]
        fn neg(self) -> Self {
            self.map2(Self::splat(-0.0), |a, b| unsafe { a.xor(b) })
        }
    }

    impl<R: Reg, const K: usize> Real for Pack<R, K> {
        const LANES: usize = K * R::W;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Pack([unsafe { R::splat(v) }; K])
        }
        #[inline(always)]
        fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
            let mut a = [0.0; 8];
            for (i, v) in a.iter_mut().take(Self::LANES).enumerate() {
                *v = f(i);
            }
            let mut out = Self::splat(0.0);
            for i in 0..K {
                out.0[i] = unsafe { R::load(a.as_ptr().add(i * R::W)) };
            }
            out
        }
        #[inline(always)]
        fn from_slice(s: &[f64]) -> Self {
            // One unaligned load per register straight from `s`, not through a stack copy.
            let s = &s[..Self::LANES];
            let mut out = Self::splat(0.0);
            for i in 0..K {
                out.0[i] = unsafe { R::load(s.as_ptr().add(i * R::W)) };
            }
            out
        }
        #[inline(always)]
        fn lane(&self, i: usize) -> f64 {
            assert!(i < Self::LANES);
            self.to_array()[i]
        }
        #[inline(always)]
        fn store(&self, out: &mut [f64]) {
            out[..Self::LANES].copy_from_slice(&self.to_array()[..Self::LANES]);
        }
        #[inline(always)]
        fn abs(self) -> Self {
            self.map2(
                Self::splat(f64::from_bits(i64::MAX as u64)),
                |a, b| unsafe { a.and(b) },
            )
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            Self::map4(self, o, self, o, |a, b, y, n| unsafe {
                R::select_ge_or_nan(a, b, y, n)
            })
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            // -max(-a, -b): the sign flips are exact, and max keeps a NaN of its first operand.
            -(-self).max(-o)
        }
        #[inline(always)]
        fn clamp_sym(self, limit: Self) -> Self {
            let lo = Self::map4(self, -limit, -limit, self, |a, b, y, n| unsafe {
                R::select_lt(a, b, y, n)
            });
            Self::map4(self, limit, limit, lo, |a, b, y, n| unsafe {
                R::select_gt(a, b, y, n)
            })
        }
        #[inline(always)]
        fn at_limit(self, limit: Self) -> Self {
            self.abs()
                .ge_select(limit, Self::splat(1.0), Self::splat(0.0))
        }
        #[inline(always)]
        fn ge_select(self, o: Self, yes: Self, no: Self) -> Self {
            Self::map4(self, o, yes, no, |a, b, y, n| unsafe {
                R::select_ge(a, b, y, n)
            })
        }
        #[inline(always)]
        fn gt_select(self, o: Self, yes: Self, no: Self) -> Self {
            Self::map4(self, o, yes, no, |a, b, y, n| unsafe {
                R::select_gt(a, b, y, n)
            })
        }
        #[inline(always)]
        fn enter<T: Task>(task: T) -> T::Output {
            // SAFETY: the module contract (a Pack exists only where R's instructions do).
            unsafe { R::enter(task) }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::simd::lanes::Real;

    /// Every lane operation of a pack against the plain-f64 implementation of [`Real`], bit
    /// for bit, on the values where IEEE semantics differ (signed zeros, NaN, infinities,
    /// subnormals), in every lane position. A NaN only has to be a NaN: its sign is not part
    /// of the contract (`wide`'s SSE2 `f64x8` gives `0 - NaN = -NaN` where scalar `subsd`
    /// keeps the operand's sign); a diverged lane is reported by where, not by its NaN bits.
    fn same_as_scalar<T: Real>() {
        let vals = [
            -1.0,
            0.0,
            -0.0,
            2.5,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-310,
            -3.0e300,
        ];
        let n = vals.len();
        for shift in 0..n {
            let a = T::from_fn(|l| vals[(l + shift) % n]);
            let b = T::from_fn(|l| vals[(3 * l + 1) % n]);
            let (y, z) = (T::splat(7.0), T::splat(-7.0));
            type Scalar = fn(f64, f64) -> f64;
            let ops: [(T, Scalar); 11] = [
                (a + b, |x, y| x + y),
                (a - b, |x, y| x - y),
                (a * b, |x, y| x * y),
                (-a, |x, _| -x),
                (a.abs(), |x, _| x.abs()),
                (a.max(b), |x, y| Real::max(x, y)),
                (a.clamp_sym(b.abs()), |x, y| Real::clamp_sym(x, y.abs())),
                (a.at_limit(b), |x, y| Real::at_limit(x, y)),
                (a.ge_select(b, y, z), |x, y| {
                    Real::ge_select(x, y, 7.0, -7.0)
                }),
                (a.gt_select(b, y, z), |x, y| {
                    Real::gt_select(x, y, 7.0, -7.0)
                }),
                (T::splat(a.lane(0)), |_, _| 0.0),
            ];
            for (k, (v, f)) in ops.iter().enumerate().take(10) {
                for l in 0..T::LANES {
                    let want = f(a.lane(l), b.lane(l));
                    let got = v.lane(l);
                    assert!(
                        got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                        "{} op {k} lane {l}: {} {}",
                        std::any::type_name::<T>(),
                        a.lane(l),
                        b.lane(l)
                    );
                }
            }
            let s = ops[10].0;
            assert!((0..T::LANES).all(|l| s.lane(l).to_bits() == a.lane(0).to_bits()));
        }
    }

    #[test]
    fn packs_are_scalar_ieee_arithmetic() {
        // compares with: f64's own operators and comparisons
        if Simd::Avx2.supported() {
            same_as_scalar::<Avx2x4>();
            same_as_scalar::<x86::Pack<std::arch::x86_64::__m256d, 2>>();
        }
        if Simd::Avx512.supported() {
            same_as_scalar::<Avx512x8>();
        }
        same_as_scalar::<crate::simd::f64x8>();
    }
}
