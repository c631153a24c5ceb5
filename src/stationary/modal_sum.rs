//! The stationary start's sum over a road's lines, in the eigenbasis of the closed loop: the
//! modal coordinates of the state and, with a [`FilterPlan`], the comfort filters' stationary
//! states, eight lines to a block in SIMD lanes, bit-equal on every instruction set.

use super::{Modal, C};
use crate::comfort::stationary::{FilterPlan, FilterStates, PlanLanes, BLOCK};

/// `q_k = sum over lines of (sum_c (H_kc + i w R_kc) h_c) / (i w - lambda_k)`, the modal
/// coordinates of the stationary state, eight lines at a time on the active path
/// ([`crate::simd`]), the lines in lanes. Each lane performs the very sequence of IEEE
/// operations `num_complex` performs for `(wh + jw * wr) * h`, `num +=` and `num / (jw -
/// lambda)` (products by the zero real part of `jw` included); line `j` of each block of eight
/// adds to virtual lane `j` whatever the lane width, and the eight are added in order at the
/// end, so the sums are the same bits on every path (tested against the complex-number loop
/// summed in that order).
///
/// With `plan`, each line's body accelerations (`i w sum_k V_rk q_k(line)` for the heave,
/// pitch and roll rates, `rows` holding those rows of `V`) drive the plan's filters in the same
/// pass ([`crate::comfort::stationary`]): their stationary states come out beside `q`.
pub(super) struct ModalSum<'a, I> {
    pub(super) modal: &'a Modal,
    pub(super) lines: I,
    pub(super) speed: f64,
    pub(super) rows: Option<&'a [Vec<C>; 3]>,
    pub(super) plan: Option<&'a FilterPlan>,
}

/// What [`ModalSum`] gives: `q` per mode, and the plan's states (per channel, per section).
pub(super) type ModalOut = (Vec<C>, Option<FilterStates>);

impl<I: Iterator<Item = (f64, [C; 4])>> ModalSum<'_, I> {
    pub(super) fn run_on_best(self) -> ModalOut {
        self.run_on(crate::simd::active_or_baseline())
    }

    pub(super) fn run_on(self, s: crate::simd::Simd) -> ModalOut {
        crate::simd::on_lanes(s, self)
    }
}

impl<I: Iterator<Item = (f64, [C; 4])>> crate::simd::LaneTask for ModalSum<'_, I> {
    type Output = ModalOut;
    #[inline(always)]
    fn run<T: crate::simd::Real>(self) -> ModalOut {
        let ModalSum {
            modal: m,
            mut lines,
            speed,
            rows,
            plan,
        } = self;
        let n = m.lambda.len();
        let w_lanes = T::LANES;
        let slots = BLOCK / w_lanes;
        let zero = T::splat(0.0);
        struct Mode<T> {
            whr: [T; 4],
            whi: [T; 4],
            wrr: [T; 4],
            wri: [T; 4],
            lr: T,
            li: T,
            /// The body rates' entries of V (zero without `rows`).
            vr: [T; 3],
            vi: [T; 3],
        }
        let modes: Vec<Mode<T>> = (0..n)
            .map(|k| Mode {
                whr: m.height[k].map(|v| T::splat(v.re)),
                whi: m.height[k].map(|v| T::splat(v.im)),
                wrr: m.rate[k].map(|v| T::splat(v.re)),
                wri: m.rate[k].map(|v| T::splat(v.im)),
                lr: T::splat(m.lambda[k].re),
                li: T::splat(m.lambda[k].im),
                vr: [0, 1, 2].map(|r| T::splat(rows.map_or(0.0, |v| v[r][k].re))),
                vi: [0, 1, 2].map(|r| T::splat(rows.map_or(0.0, |v| v[r][k].im))),
            })
            .collect();
        // q[k * slots + slot]: mode k's sums of the lines in the slot's lanes
        let mut q: Vec<(T, T)> = vec![(zero, zero); n * slots];
        let mut filters = plan.map(PlanLanes::<T>::new);
        let two_pi = 2.0 * std::f64::consts::PI;
        let silent = (0.0, [C::new(0.0, 0.0); 4]);
        loop {
            let mut block = [silent; BLOCK];
            let mut count = 0;
            for (slot, line) in block.iter_mut().zip(lines.by_ref()) {
                *slot = line;
                count += 1;
            }
            if count == 0 {
                break;
            }
            // A silent line (h = 0 at w = 0) adds exactly 0 (lambda is never 0).
            let omega: [f64; BLOCK] = std::array::from_fn(|j| {
                if j < count {
                    two_pi * block[j].0 * speed
                } else {
                    0.0
                }
            });
            if let Some(f) = filters.as_mut() {
                f.start_block(&omega);
            }
            for sub in 0..slots {
                let at = |l: usize| &block[sub * w_lanes + l];
                let w = T::from_fn(|l| omega[sub * w_lanes + l]);
                // Loops, not `array::from_fn` / `array::map` with closures: split over codegen
                // units, those generic helpers were compiled apart from the instruction set's
                // entry, without its features, so every vector operation in them became a call.
                let (mut hr, mut hi) = ([zero; 4], [zero; 4]);
                for c in 0..4 {
                    hr[c] = T::from_fn(|l| at(l).1[c].re);
                    hi[c] = T::from_fn(|l| at(l).1[c].im);
                }
                let mut rate = [(zero, zero); 3];
                for (k, md) in modes.iter().enumerate() {
                    let (mut nr, mut ni) = (zero, zero);
                    for c in 0..4 {
                        // jw * wr: (0 wr.re - w wr.im, 0 wr.im + w wr.re)
                        let pr = zero * md.wrr[c] - w * md.wri[c];
                        let pi = zero * md.wri[c] + w * md.wrr[c];
                        let (tr, ti) = (md.whr[c] + pr, md.whi[c] + pi);
                        nr = nr + (tr * hr[c] - ti * hi[c]);
                        ni = ni + (tr * hi[c] + ti * hr[c]);
                    }
                    // num / (jw - lambda), as num_complex divides
                    let (dr, di) = (zero - md.lr, w - md.li);
                    let norm = dr * dr + di * di;
                    let tr = (nr * dr + ni * di) / norm;
                    let ti = (ni * dr - nr * di) / norm;
                    let qk = &mut q[k * slots + sub];
                    *qk = (qk.0 + tr, qk.1 + ti);
                    if filters.is_some() {
                        for (r, acc) in rate.iter_mut().enumerate() {
                            let (vr, vi) = (md.vr[r], md.vi[r]);
                            *acc = (acc.0 + (vr * tr - vi * ti), acc.1 + (vr * ti + vi * tr));
                        }
                    }
                }
                if let Some(f) = filters.as_mut() {
                    // the accelerations: i w times the rates
                    let mut accel = [(zero, zero); 3];
                    for (a, &(re, im)) in accel.iter_mut().zip(&rate) {
                        *a = (zero - w * im, w * re);
                    }
                    f.add(sub, w, &accel);
                }
            }
            if count < BLOCK {
                break;
            }
        }
        let q = (0..n)
            .map(|k| {
                let (mut re, mut im) = ([0.0; BLOCK], [0.0; BLOCK]);
                for slot in 0..slots {
                    q[k * slots + slot].0.store(&mut re[slot * w_lanes..]);
                    q[k * slots + slot].1.store(&mut im[slot * w_lanes..]);
                }
                let mut sum = C::new(0.0, 0.0);
                for v in 0..BLOCK {
                    sum.re += re[v];
                    sum.im += im[v];
                }
                sum
            })
            .collect();
        (q, filters.map(|f| f.finish()))
    }
}

/// The complex-number loop [`ModalSum`] replaced, kept as its reference (tests).
#[cfg(test)]
pub(super) fn modal_sum_complex(
    m: &Modal,
    lines: impl Iterator<Item = (f64, C, C)>,
    corners: impl Fn(f64, C, C) -> [C; 4],
    speed: f64,
) -> Vec<C> {
    // Line j of each block of eight in its own partial sum, the eight added in order at the
    // end: the order ModalSum adds in.
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut part = vec![[C::new(0.0, 0.0); BLOCK]; m.lambda.len()];
    for (i, (n, zl, zr)) in lines.enumerate() {
        let omega = two_pi * n * speed;
        let jw = C::new(0.0, omega);
        let h = corners(n, zl, zr);
        for (k, pk) in part.iter_mut().enumerate() {
            let (wh, wr) = (&m.height[k], &m.rate[k]);
            let mut num = C::new(0.0, 0.0);
            for c in 0..4 {
                num += (wh[c] + jw * wr[c]) * h[c];
            }
            pk[i % BLOCK] += num / (jw - m.lambda[k]);
        }
    }
    part.iter()
        .map(|p| p.iter().fold(C::new(0.0, 0.0), |s, v| s + v))
        .collect()
}
