//! Roads kept for the calls that drive them again.
//!
//! An optimisation loop, a study with common random numbers (`damperx.sweep`'s default) or a
//! repeated small batch drives the same few roads call after call: road `i` of `seed` is one
//! road whatever the car, controller or speed ([`super`]). Generating it costs more than
//! driving it for seconds (on the default road: 2,822 lines drawn, two 23,040-point FFTs,
//! ~0.5 ms), so a road that small batches ask for a second time is kept process-wide, with its
//! lines and the stretch of grid synthesised, and a later request for a stretch inside a kept
//! one is a copy. (Kept on the second request, not the first: a loop that never drives a road
//! twice then allocates and copies nothing.)
//!
//! A road is kept as a tyre sees it: under a tyre footprint its lines are the averaged road's
//! ([`crate::road::footprint::filter_lines`]), so the footprint is part of the road's key.
//!
//! Contracts:
//! - What [`generate_into`] writes is bit for bit what [`Iso8608Generator::generate_into`]
//!   writes for the same request (then filtered by the footprint, when there is one): a grid
//!   point's value does not depend on where its stretch starts, so a slice of a kept stretch
//!   is the shorter stretch (tested against fresh generation).
//! - At most [`KEEP`] roads of at most [`KEEP_BYTES`] each are kept (32 MB), most recently
//!   used first; [`forget`] drops them.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use super::generator::{Iso8608Generator, RandomRoad, RoadLines};
use super::profile::TwoTrackProfile;
use crate::error::Result;
use crate::memo::to_front;

/// Most roads kept; a batch of more roads than this keeps none (it would only push out the
/// roads of the loop around it, and a large batch drives each road once).
pub const KEEP: usize = 32;
/// Largest road (lines and stretch) kept, bytes: 1 MB holds the default road's lines and a
/// stretch of ~50,000 grid points (over 2 km).
pub const KEEP_BYTES: usize = 1 << 20;

/// A road's identity as the wheels see it: its definition, master seed, road number and the
/// bits of the tyre footprint (m) it is averaged over.
pub type RoadKey = (RandomRoad, u64, u64, u64);

struct Kept {
    key: RoadKey,
    /// The `[x_lo, x_hi]` asked for when it was synthesised, m, and its grid indices.
    x: (f64, f64),
    j: (i64, i64),
    lines: RoadLines,
    profile: TwoTrackProfile,
}

impl Kept {
    fn bytes(&self) -> usize {
        let c = std::mem::size_of::<num_complex::Complex64>();
        let f = std::mem::size_of::<f64>();
        (self.lines.left.capacity() + self.lines.right.capacity()) * c
            + (self.profile.left.capacity() + self.profile.right.capacity()) * f
    }

    /// Copies the lines and the grid points `j.0..=j.1` (inside the kept stretch) out.
    fn copy_into(&self, j: (i64, i64), dx: f64, lines: &mut RoadLines, out: &mut TwoTrackProfile) {
        lines.clone_from(&self.lines);
        let (a, b) = ((j.0 - self.j.0) as usize, (j.1 - self.j.0) as usize);
        out.x0 = j.0 as f64 * dx;
        out.dx = dx;
        out.left.clear();
        out.left.extend_from_slice(&self.profile.left[a..=b]);
        out.right.clear();
        out.right.extend_from_slice(&self.profile.right[a..=b]);
    }
}

static KEPT: Mutex<Vec<Arc<Kept>>> = Mutex::new(Vec::new());

/// Drops every kept road (the next request generates its road again; results are the same).
pub fn forget() {
    KEPT.lock().unwrap_or_else(|e| e.into_inner()).clear();
    SEEN.lock().unwrap_or_else(|e| e.into_inner()).clear();
}

/// Number of roads kept now.
pub fn kept_count() -> usize {
    KEPT.lock().unwrap_or_else(|e| e.into_inner()).len()
}

static HITS: AtomicU64 = AtomicU64::new(0);

/// Requests [`generate_into`] answered by copying a kept road, since the process started (so a
/// test can tell that roads were reused, which their bits alone cannot show).
pub fn hit_count() -> u64 {
    HITS.load(Ordering::Relaxed)
}

/// Roads asked for once, most recent first: a road is kept on its second request, so a
/// loop of batches that never drives a road twice (a sweep without common random numbers)
/// copies and allocates nothing.
static SEEN: Mutex<Vec<RoadKey>> = Mutex::new(Vec::new());
const SEEN_KEEP: usize = 4 * KEEP;

/// Road `(seed, index, footprint)`: road `index` of master `seed` on `gen`'s road, averaged
/// over a tyre footprint of `footprint` m. Its lines into `lines` and its grid over `[x_lo, x_hi]` into `out`, exactly
/// as [`Iso8608Generator::generate_into`] writes them with the lines filtered first.
/// A kept road covering the stretch is copied. Otherwise the road is generated and, when
/// `keep` and it was asked for before, kept (over the union of this stretch and the one kept
/// before, so that calls alternating between two stretches, e.g. two speeds, both find it).
/// Returns whether the road is kept now.
pub fn generate_into(
    gen: &mut Iso8608Generator,
    (seed, index, footprint): (u64, u64, f64),
    (x_lo, x_hi): (f64, f64),
    keep: bool,
    lines: &mut RoadLines,
    out: &mut TwoTrackProfile,
) -> Result<bool> {
    let j = gen.stretch(x_lo, x_hi)?;
    let key = (*gen.road(), seed, index, footprint.to_bits());
    let found = {
        let mut kept = KEPT.lock().unwrap_or_else(|e| e.into_inner());
        to_front(&mut kept, |k| k.key == key).cloned()
    };
    if let Some(k) = &found {
        if k.j.0 <= j.0 && j.1 <= k.j.1 {
            k.copy_into(j, gen.dx(), lines, out);
            HITS.fetch_add(1, Ordering::Relaxed);
            return Ok(true);
        }
    }
    let second = keep
        && (found.is_some() || {
            let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
            let before = seen.iter().position(|s| *s == key).map(|i| seen.remove(i));
            if before.is_none() {
                seen.insert(0, key);
                seen.truncate(SEEN_KEEP);
            }
            before.is_some()
        });
    if !second {
        generate(gen, seed, index, footprint, (x_lo, x_hi), lines, out)?;
        return Ok(false);
    }
    let union = found.map_or((x_lo, x_hi), |k| (k.x.0.min(x_lo), k.x.1.max(x_hi)));
    let mut k = Kept {
        key,
        x: union,
        j: (0, 0),
        lines: RoadLines::default(),
        profile: TwoTrackProfile::default(),
    };
    let wide = gen.stretch(union.0, union.1).and_then(|w| {
        generate(
            gen,
            seed,
            index,
            footprint,
            union,
            &mut k.lines,
            &mut k.profile,
        )
        .map(|()| w)
    });
    let Ok(wide) = wide else {
        // The union is too long to synthesise: the stretch asked for alone, not kept.
        generate(gen, seed, index, footprint, (x_lo, x_hi), lines, out)?;
        return Ok(false);
    };
    k.j = wide;
    k.copy_into(j, gen.dx(), lines, out);
    if k.bytes() > KEEP_BYTES {
        return Ok(false);
    }
    let mut kept = KEPT.lock().unwrap_or_else(|e| e.into_inner());
    kept.retain(|o| o.key != key);
    kept.insert(0, Arc::new(k));
    kept.truncate(KEEP);
    Ok(true)
}

/// One road's lines and grid, on the kernel's instruction set ([`crate::simd::run_on`]): the
/// same IEEE operations, never contracted, so the same bits as the x86-64 baseline, ~3 %
/// faster on the canonical batch (AVX2 against the baseline).
fn generate(
    gen: &mut Iso8608Generator,
    seed: u64,
    index: u64,
    footprint: f64,
    x: (f64, f64),
    lines: &mut RoadLines,
    out: &mut TwoTrackProfile,
) -> Result<()> {
    crate::simd::run_on(
        crate::simd::active_or_baseline(),
        Generate {
            gen,
            seed,
            index,
            footprint,
            x,
            lines,
            out,
        },
    )
}

/// [`Iso8608Generator::generate_into`] as a [`crate::simd::Task`].
struct Generate<'a> {
    gen: &'a mut Iso8608Generator,
    seed: u64,
    index: u64,
    footprint: f64,
    x: (f64, f64),
    lines: &'a mut RoadLines,
    out: &'a mut TwoTrackProfile,
}

impl crate::simd::Task for Generate<'_> {
    type Output = Result<()>;
    #[inline(always)]
    fn run(self) -> Result<()> {
        let (lo, hi) = self.x;
        if self.footprint == 0.0 {
            return self
                .gen
                .generate_into(self.seed, self.index, lo, hi, self.lines, self.out);
        }
        self.gen.lines_into(self.seed, self.index, self.lines);
        crate::road::footprint::filter_lines(self.lines, self.footprint);
        self.gen.synthesize_into(self.lines, lo, hi, self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::iso8608::{Coherence, Iso8608, RoadClass};

    fn fresh(
        road: RandomRoad,
        seed: u64,
        index: u64,
        x: (f64, f64),
    ) -> (RoadLines, TwoTrackProfile) {
        let mut g = Iso8608Generator::new(road).unwrap();
        let (mut l, mut p) = (RoadLines::default(), TwoTrackProfile::default());
        g.generate_into(seed, index, x.0, x.1, &mut l, &mut p)
            .unwrap();
        (l, p)
    }

    fn bits(l: &RoadLines, p: &TwoTrackProfile) -> Vec<u64> {
        let mut out = vec![
            l.offset.to_bits(),
            l.k_first as u64,
            p.x0.to_bits(),
            p.dx.to_bits(),
        ];
        for z in l.left.iter().chain(&l.right) {
            out.extend([z.re.to_bits(), z.im.to_bits()]);
        }
        out.extend(p.left.iter().chain(&p.right).map(|v| v.to_bits()));
        out
    }

    /// Every answer, hit or miss, against a fresh generator's `generate_into` of the same
    /// request: sub-stretches of a kept stretch (starting off the 64-point blocks of the
    /// phase rotation), a stretch reaching past it (kept as the union), other seeds, road
    /// numbers and road definitions with the same seed and number, and requests with `keep`
    /// false; and which roads are kept (on their second request with `keep`). Run in one test
    /// because the kept roads are process-wide.
    #[test]
    fn kept_roads_are_the_roads_generated_fresh() {
        forget();
        let iso = |c| Iso8608::iso(RoadClass::C, c).unwrap();
        let a = RandomRoad::new(iso(Coherence::Isotropic { track_width: 1.59 }), 1000.0).unwrap();
        let b = RandomRoad::new(iso(Coherence::Independent), 1000.0).unwrap();
        let mut ga = Iso8608Generator::new(a).unwrap();
        let mut gb = Iso8608Generator::new(b).unwrap();
        let (mut lines, mut out) = (RoadLines::default(), TwoTrackProfile::default());
        type Case = (bool, u64, u64, (f64, f64), bool, bool, usize);
        let cases: [Case; 13] = [
            // (road b?, seed, index, stretch, keep, kept then?, roads kept after)
            (false, 7, 3, (-2.6, 220.0), true, false, 0),
            (false, 7, 3, (-2.6, 100.0), true, true, 1),
            (false, 7, 3, (1.37, 57.3), false, true, 1),
            (false, 7, 3, (-2.6, 330.0), true, true, 1),
            (false, 7, 3, (-2.6, 220.0), true, true, 1),
            (false, 8, 3, (-2.6, 220.0), true, false, 1),
            (false, 8, 3, (-2.6, 220.0), true, true, 2),
            (false, 7, 4, (-2.6, 220.0), false, false, 2),
            (false, 7, 4, (-2.6, 220.0), true, false, 2),
            (true, 7, 3, (-2.6, 220.0), true, false, 2),
            (true, 7, 3, (-2.6, 220.0), true, true, 3),
            (false, 7, 3, (10.0, 300.0), false, true, 3),
            (true, 7, 3, (-2.6, 50.0), false, true, 3),
        ];
        for (i, &(on_b, seed, index, x, keep, now, count)) in cases.iter().enumerate() {
            let (g, road) = if on_b { (&mut gb, b) } else { (&mut ga, a) };
            let got = generate_into(g, (seed, index, 0.0), x, keep, &mut lines, &mut out).unwrap();
            let (fl, fp) = fresh(road, seed, index, x);
            assert_eq!(bits(&lines, &out), bits(&fl, &fp), "case {i}");
            assert_eq!((got, kept_count()), (now, count), "case {i}");
        }
        // The road kept over the union of its stretches (-2.6 .. 330 m) answers inside it.
        let k = KEPT
            .lock()
            .unwrap()
            .iter()
            .find(|k| k.key == (a, 7, 3, 0))
            .unwrap()
            .j;
        assert_eq!(k, ga.stretch(-2.6, 330.0).unwrap());
        // Errors are those of a fresh request.
        assert!(
            generate_into(&mut ga, (7, 3, 0.0), (5.0, 5.0), true, &mut lines, &mut out).is_err()
        );
        // Under a footprint: the filtered lines synthesised, kept apart from the road without
        // one (its second request is kept, and each answers its own).
        let mut lf = fresh(a, 7, 3, (-2.6, 220.0)).0;
        crate::road::footprint::filter_lines(&mut lf, 0.2);
        let mut pf = TwoTrackProfile::default();
        ga.synthesize_into(&lf, -2.6, 220.0, &mut pf).unwrap();
        for _ in 0..2 {
            generate_into(
                &mut ga,
                (7, 3, 0.2),
                (-2.6, 220.0),
                true,
                &mut lines,
                &mut out,
            )
            .unwrap();
            assert_eq!(bits(&lines, &out), bits(&lf, &pf));
        }
        generate_into(
            &mut ga,
            (7, 3, 0.0),
            (-2.6, 220.0),
            true,
            &mut lines,
            &mut out,
        )
        .unwrap();
        let (fl, fp) = fresh(a, 7, 3, (-2.6, 220.0));
        assert_eq!(bits(&lines, &out), bits(&fl, &fp));
        forget();
        assert_eq!(kept_count(), 0);
    }
}
