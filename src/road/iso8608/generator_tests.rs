//! The generator's tests: the class table's variance, the PSD by Welch, the coherency, the
//! grid against the line sum, determinism.

use super::*;
use crate::road::iso8608::coherency::isotropic_coherency;
use crate::road::iso8608::spec::RoadClass;

// ---------- small Welch estimator (Hann window, 50 % overlap), independent of the
// generator: only rustfft's forward transform is shared.
struct Welch {
    seg: usize,
    dx: f64,
    window: Vec<f64>,
    fft: Arc<dyn Fft<f64>>,
    sll: Vec<f64>,
    srr: Vec<f64>,
    slr: Vec<Complex64>,
    count: usize,
}

impl Welch {
    fn new(seg: usize, dx: f64) -> Self {
        let window = (0..seg)
            .map(|j| 0.5 - 0.5 * (2.0 * PI * j as f64 / seg as f64).cos())
            .collect();
        let fft = FftPlanner::new().plan_fft_forward(seg);
        Welch {
            seg,
            dx,
            window,
            fft,
            sll: vec![0.0; seg / 2 + 1],
            srr: vec![0.0; seg / 2 + 1],
            slr: vec![Complex64::new(0.0, 0.0); seg / 2 + 1],
            count: 0,
        }
    }

    fn add(&mut self, left: &[f64], right: &[f64]) {
        let mut a = vec![Complex64::new(0.0, 0.0); self.seg];
        let mut b = vec![Complex64::new(0.0, 0.0); self.seg];
        let mut start = 0;
        while start + self.seg <= left.len() {
            for j in 0..self.seg {
                a[j] = Complex64::new(left[start + j] * self.window[j], 0.0);
                b[j] = Complex64::new(right[start + j] * self.window[j], 0.0);
            }
            self.fft.process(&mut a);
            self.fft.process(&mut b);
            for k in 0..=self.seg / 2 {
                self.sll[k] += a[k].norm_sqr();
                self.srr[k] += b[k].norm_sqr();
                self.slr[k] += a[k] * b[k].conj();
            }
            self.count += 1;
            start += self.seg / 2;
        }
    }

    fn freq(&self, k: usize) -> f64 {
        k as f64 / (self.seg as f64 * self.dx)
    }

    /// One-sided PSD scale: 2 dx / (sum w^2) per segment.
    fn scale(&self) -> f64 {
        let u: f64 = self.window.iter().map(|w| w * w).sum();
        2.0 * self.dx / (u * self.count as f64)
    }

    /// Bin index nearest to n.
    fn bin(&self, n: f64) -> usize {
        (n * self.seg as f64 * self.dx).round() as usize
    }

    /// Mean over bins k-h..=k+h of (PSD estimate / model(n_k)), left and right.
    fn ratio_around(&self, n: f64, h: usize, model: impl Fn(f64) -> f64) -> (f64, f64) {
        let k = self.bin(n);
        let s = self.scale();
        let (mut l, mut r) = (0.0, 0.0);
        for j in k - h..=k + h {
            let g = model(self.freq(j));
            l += self.sll[j] * s / g;
            r += self.srr[j] * s / g;
        }
        let m = (2 * h + 1) as f64;
        (l / m, r / m)
    }

    /// (PSD left, PSD right, cross) averaged over bins k-h..=k+h.
    fn around(&self, n: f64, h: usize) -> (f64, f64, Complex64) {
        let k = self.bin(n);
        let s = self.scale();
        let (mut l, mut r, mut c) = (0.0, 0.0, Complex64::new(0.0, 0.0));
        for j in k - h..=k + h {
            l += self.sll[j];
            r += self.srr[j];
            c += self.slr[j];
        }
        let m = (2 * h + 1) as f64;
        (l * s / m, r * s / m, c * (s / m))
    }
}

fn log_points(a: f64, b: f64, count: usize) -> Vec<f64> {
    (0..count)
        .map(|i| a * (b / a).powf(i as f64 / (count - 1) as f64))
        .collect()
}

/// Welch estimate over `roads` roads of `length` m, each synthesised over its whole length
/// on its own grid.
fn welch_roads(spec: Iso8608, seed: u64, roads: u64, length: f64) -> Welch {
    let mut gen = Iso8608Generator::new(RandomRoad::new(spec, length).unwrap()).unwrap();
    let mut w = Welch::new(8192, gen.dx());
    let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
    for r in 0..roads {
        gen.generate_into(seed, r, 0.0, length, &mut lines, &mut p)
            .unwrap();
        w.add(&p.left, &p.right);
    }
    w
}

#[test]
fn welch_psd_matches_gd_in_band_and_zero_outside() {
    // Welch (Hann, 8192-sample segments = ~360 m, 50 % overlap) over 80 roads of
    // 4000 m at the road grid (dx ~ 0.044 m): ~21 segments per road, ~1700 averages, each check point the
    // mean of estimate/Gd(n_k) over 5 adjacent bins; relative standard error ~2 %. Versus the
    // analytic Gd(n), tolerance +-10 %, both tracks, 12 log-spaced points in
    // [2 n_min, 0.8 n_max]. Out of band (n in [3.5, 9] cycle/m, below Nyquist ~11):
    // estimate < 1e-4 Gd(n_max).
    let spec = Iso8608::iso(RoadClass::D, Coherence::Independent).unwrap();
    let w = welch_roads(spec, 11, 80, 4000.0);
    for n in log_points(2.0 * spec.n_min, 0.8 * spec.n_max, 12) {
        let (l, r) = w.ratio_around(n, 2, |f| spec.psd(f));
        assert!((l - 1.0).abs() < 0.10, "left n={n} ratio {l}");
        assert!((r - 1.0).abs() < 0.10, "right n={n} ratio {r}");
    }
    let edge = spec.psd(spec.n_max);
    for n in [3.5, 5.0, 7.0, 9.0] {
        let (l, r, _) = w.around(n, 2);
        assert!(l < 1e-4 * edge && r < 1e-4 * edge, "n={n}: {l} {r}");
    }
}

#[test]
fn welch_psd_narrow_band_and_waviness() {
    // Band [0.05, 1] cycle/m, w = 3, class B; 80 roads of 4000 m on their grid (each road
    // holds ~4 lines per Welch bin, so roads, not segments, set the error: ~2.5 %).
    // In band (0.08..0.8): +-10 %; below the band (0.01, 0.02) and above (1.5..3.5, the
    // grid of n_max = 1 has its Nyquist at 4):
    // < 1e-3 of Gd at the nearest band edge.
    let spec = Iso8608::new(RoadClass::B, 3.0, 0.05, 1.0, Coherence::Identical).unwrap();
    let w = welch_roads(spec, 3, 80, 4000.0);
    for n in log_points(0.08, 0.8, 8) {
        let (l, _, _) = w.around(n, 2);
        assert!(
            (l / spec.psd(n) - 1.0).abs() < 0.10,
            "n={n} {}",
            l / spec.psd(n)
        );
    }
    for n in [0.01, 0.02] {
        let (l, _, _) = w.around(n, 1);
        assert!(l < 1e-3 * spec.psd(spec.n_min), "n={n}: {l}");
    }
    for n in [1.5, 2.5, 3.5] {
        let (l, _, _) = w.around(n, 2);
        assert!(l < 1e-3 * spec.psd(spec.n_max), "n={n}: {l}");
    }
}

#[test]
fn variance_matches_class_table() {
    // Mean square of both tracks, averaged over 40 roads of 4000 m on their grid, per
    // class B, C, D (separate seeds), compared with the table value of the class times
    // n0^2 (1/n_min - 1/n_max) (w = 2 integral, written out here). Per-road relative
    // spread is ~9 % (low-wavenumber dominated), so the mean of 80 tracks has ~1.5 %
    // standard error (the test also checks 4 standard errors < tolerance); tolerance 6 %.
    // Hence B : C : D variances are 1 : 4 : 16 within that tolerance.
    let table = [
        (RoadClass::B, 64e-6),
        (RoadClass::C, 256e-6),
        (RoadClass::D, 1024e-6),
    ];
    let mut means = Vec::new();
    for (i, (class, gd)) in table.iter().enumerate() {
        let expected = gd * 0.1 * 0.1 * (1.0 / 0.011 - 1.0 / 2.83);
        let spec = Iso8608::iso(*class, Coherence::Independent).unwrap();
        let mut gen = Iso8608Generator::new(RandomRoad::new(spec, 4000.0).unwrap()).unwrap();
        let mut ms = Vec::new();
        for r in 0..40 {
            let (_, p) = gen.generate(1000 + i as u64, r, 0.0, 4000.0).unwrap();
            for t in [&p.left, &p.right] {
                ms.push(t.iter().map(|h| h * h).sum::<f64>() / t.len() as f64);
            }
        }
        let m = ms.iter().sum::<f64>() / ms.len() as f64;
        let sd = (ms.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (ms.len() - 1) as f64).sqrt();
        let se = sd / (ms.len() as f64).sqrt() / expected;
        assert!(
            4.0 * se < 0.06,
            "standard error {se} too large for the tolerance"
        );
        assert!(
            (m / expected - 1.0).abs() < 0.06,
            "{class:?}: {m} vs {expected}"
        );
        means.push(m);
    }
    assert!((means[1] / means[0] / 4.0 - 1.0).abs() < 0.12);
    assert!((means[2] / means[1] / 4.0 - 1.0).abs() < 0.12);
}

#[test]
fn coherence_of_the_pair() {
    // Welch cross-spectrum over 40 roads of 4000 m (road grid, ~840 segments, 3-bin
    // averages). Isotropic, B = 1.5 m, w = 2: estimated coherency Re(S_LR)/sqrt(S_LL
    // S_RR) vs z K1(z) and magnitude-squared coherence vs (z K1(z))^2, at 8 log-spaced
    // points in [0.02, 0.4] cycle/m (gamma^2 from ~0.9 to ~0.01); tolerance 0.05
    // absolute (estimator standard deviation ~0.01). Independent: gamma^2 < 0.02 (bias
    // ~1/averages). Identical: gamma^2 > 0.9999.
    let iso = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.5 }).unwrap();
    let w = welch_roads(iso, 21, 40, 4000.0);
    for n in log_points(0.02, 0.4, 8) {
        let z = 2.0 * PI * n * 1.5;
        let rho = isotropic_coherency(1.0, z);
        let (l, r, c) = w.around(n, 1);
        let est_rho = c.re / (l * r).sqrt();
        let est_msc = c.norm_sqr() / (l * r);
        assert!(
            (est_rho - rho).abs() < 0.05,
            "n={n}: rho {est_rho} vs {rho}"
        );
        assert!(
            (est_msc - rho * rho).abs() < 0.05,
            "n={n}: msc {est_msc} vs {}",
            rho * rho
        );
    }
    let ind = Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap();
    let w = welch_roads(ind, 22, 20, 4000.0);
    for n in log_points(0.02, 2.0, 10) {
        let (l, r, c) = w.around(n, 1);
        assert!(c.norm_sqr() / (l * r) < 0.02, "independent n={n}");
    }
    let same = Iso8608::iso(RoadClass::C, Coherence::Identical).unwrap();
    let mut gen = Iso8608Generator::new(RandomRoad::new(same, 500.0).unwrap()).unwrap();
    let (_, p) = gen.generate(5, 0, 0.0, 500.0).unwrap();
    assert_eq!(p.left, p.right);
    assert!(p.left.iter().any(|&h| h != 0.0));
    let w = welch_roads(same, 23, 5, 4000.0);
    for n in log_points(0.02, 2.0, 10) {
        let (l, r, c) = w.around(n, 1);
        assert!(c.norm_sqr() / (l * r) > 0.9999, "identical n={n}");
    }
}

#[test]
fn gaussian_coefficients_not_random_phase() {
    // A band [0.1, 0.2] cycle/m on a 40 m road holds exactly 4 lines whatever the offset.
    // With complex Gaussian amplitudes (Rayleigh moduli) h(x) is Gaussian: kurtosis 3 (a
    // scale mixture over the offset adds ~0.01); a random-phase cosine sum of 4 fixed
    // amplitudes would give ~2.6. 4000 roads x 2 tracks: kurtosis standard error ~0.055,
    // tolerance 0.2. Also E[h^2] = band integral of Gd, written out for w = 2 (relative
    // standard error ~2.2 %), tolerance 8 %.
    let spec = Iso8608::new(RoadClass::C, 2.0, 0.1, 0.2, Coherence::Independent).unwrap();
    let road = RandomRoad::new(spec, 40.0).unwrap();
    let gen = Iso8608Generator::new(road).unwrap();
    let mut lines = RoadLines::default();
    let (mut s2, mut s4, mut cnt) = (0.0, 0.0, 0.0);
    for r in 0..4000 {
        gen.lines_into(9, r, &mut lines);
        let in_band = (0..lines.left.len())
            .filter(|&i| spec.psd(lines.wavenumber(i)) > 0.0)
            .count();
        assert!((4..=5).contains(&in_band), "{in_band} lines in band");
        let (l, rr) = lines.height(3.7);
        for h in [l, rr] {
            s2 += h * h;
            s4 += h.powi(4);
            cnt += 1.0;
        }
    }
    let m2 = s2 / cnt;
    let kurt = (s4 / cnt) / (m2 * m2);
    assert!((kurt - 3.0).abs() < 0.2, "kurtosis {kurt}");
    let expected = 256e-6 * 0.1 * 0.1 * (1.0 / 0.1 - 1.0 / 0.2);
    assert!((m2 / expected - 1.0).abs() < 0.08, "{m2} vs {expected}");
}

#[test]
fn grid_is_the_line_sum() {
    // The FFT grid against the lines summed one by one at the grid points (an independent
    // evaluation of the same definition), for a coherent pair and for identical tracks:
    // agreement to 1e-12 of the road's RMS, at negative x and past the road's length too.
    for coherence in [
        Coherence::Isotropic { track_width: 1.5 },
        Coherence::Identical,
    ] {
        let spec = Iso8608::iso(RoadClass::D, coherence).unwrap();
        let road = RandomRoad::new(spec, 400.0).unwrap();
        let mut gen = Iso8608Generator::new(road).unwrap();
        let (lines, p) = gen.generate(3, 7, -30.0, 430.0).unwrap();
        let rms = spec.variance().sqrt();
        for j in (0..p.len()).step_by(997) {
            let x = p.x0 + j as f64 * p.dx;
            let (l, r) = lines.height(x);
            assert!((p.left[j] - l).abs() < 1e-12 * rms, "x={x}");
            assert!((p.right[j] - r).abs() < 1e-12 * rms, "x={x}");
        }
        if coherence == Coherence::Identical {
            assert_eq!(p.left, p.right);
        }
    }
}

#[test]
fn coherency_table_matches_the_formula() {
    // The generator's interpolated coherency against the closed form at random comb
    // positions of a 1 km road: 1e-6 absolute.
    let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.2 }).unwrap();
    let road = RandomRoad::new(spec, 1000.0).unwrap();
    let gen = Iso8608Generator::new(road).unwrap();
    let range = road.lines();
    let mut rng = road_rng(1, 2);
    for _ in 0..2000 {
        let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let comb = *range.start() as f64 + u * (range.end() - range.start()) as f64;
        let exact = spec.coherency(comb / 1000.0);
        assert!((gen.coherency(comb) - exact).abs() < 1e-6, "comb {comb}");
    }
}

#[test]
fn interpolation_gain_matches_phase_averaged_interpolant() {
    // The PSD factor against the mean square of the linear interpolant of a unit sinusoid
    // sampled on a grid dx, averaged over many positions and phases (written out here):
    // in-band power sinc^4 plus images; for n dx <= 1/8 the images add < 1e-3.
    let dx = 0.05;
    for n in [0.1, 0.8, 2.5] {
        let (mut ms, mut count) = (0.0, 0.0);
        for ph in 0..16 {
            let phi = ph as f64 * 0.39;
            for m in 0..20000 {
                let x = m as f64 * 0.0123457;
                let i = (x / dx).floor();
                let w = x / dx - i;
                let f = |j: f64| (2.0 * PI * n * j * dx + phi).cos();
                let v = f(i) * (1.0 - w) + f(i + 1.0) * w;
                ms += v * v;
                count += 1.0;
            }
        }
        let ratio = (ms / count) / 0.5;
        let g = interpolation_gain(n, dx);
        assert!(
            ratio >= g - 2e-3 && ratio - g < 2e-3,
            "n={n}: {ratio} vs {g}"
        );
    }
}

#[test]
fn determinism_and_independence_of_roads() {
    let spec = Iso8608::iso(RoadClass::D, Coherence::Isotropic { track_width: 1.6 }).unwrap();
    let road = RandomRoad::new(spec, 1000.0).unwrap();
    let bits = |p: &TwoTrackProfile| -> Vec<u64> {
        p.left.iter().chain(&p.right).map(|v| v.to_bits()).collect()
    };
    let generate = move |seed, idx, lo, hi| {
        Iso8608Generator::new(road)
            .unwrap()
            .generate(seed, idx, lo, hi)
            .unwrap()
            .1
    };
    let a = generate(42, 5, 0.0, 203.1);
    assert_eq!(bits(&a), bits(&generate(42, 5, 0.0, 203.1)));
    // Road 5 after roads 0..4 on the same generator.
    let mut gen = Iso8608Generator::new(road).unwrap();
    let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
    for r in 0..5 {
        gen.generate_into(42, r, 0.0, 203.1, &mut lines, &mut p)
            .unwrap();
        assert_ne!(bits(&p), bits(&a));
    }
    gen.generate_into(42, 5, 0.0, 203.1, &mut lines, &mut p)
        .unwrap();
    assert_eq!(bits(&p), bits(&a));
    // Other seed differs; another stretch of the same road has the same grid values, bit
    // for bit, where the two overlap.
    assert_ne!(bits(&generate(43, 5, 0.0, 203.1)), bits(&a));
    let d = generate(42, 5, 100.0, 603.1);
    let shift = ((d.x0 - a.x0) / a.dx).round() as usize;
    assert_eq!(d.dx, a.dx);
    for j in 0..a.len() - shift {
        assert_eq!(a.left[j + shift].to_bits(), d.left[j].to_bits(), "j={j}");
        assert_eq!(a.right[j + shift].to_bits(), d.right[j].to_bits(), "j={j}");
    }
    // Threads.
    let handles: Vec<_> = (0..2)
        .map(|_| std::thread::spawn(move || generate(42, 5, 0.0, 203.1)))
        .collect();
    for h in handles {
        assert_eq!(bits(&h.join().unwrap()), bits(&a));
    }
}

#[test]
fn bad_roads_are_errors() {
    let ind = Coherence::Independent;
    let spec = Iso8608::iso(RoadClass::A, ind).unwrap();
    let rname = |r: Result<RandomRoad>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected an error, got {other:?}"),
    };
    assert_eq!(rname(RandomRoad::new(spec, 300.0)), "length"); // < 4 / n_min = 364 m
    assert_eq!(rname(RandomRoad::new(spec, f64::NAN)), "length");
    assert_eq!(rname(RandomRoad::new(spec, f64::INFINITY)), "length");
    assert_eq!(rname(RandomRoad::new(spec, 1e9)), "length"); // grid too large
                                                             // Tiny n_min needs a road longer than the grid allows.
    let tiny = Iso8608::new(RoadClass::A, 2.0, 1e-9, 2.83, ind).unwrap();
    assert_eq!(rname(RandomRoad::new(tiny, 4e9)), "length");
    // Public fields are re-validated.
    let mut broken = RandomRoad::new(spec, 1000.0).unwrap();
    broken.spec.waviness = f64::NAN;
    assert_eq!(
        match Iso8608Generator::new(broken) {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        },
        "waviness"
    );
    let mut gen = Iso8608Generator::new(RandomRoad::new(spec, 1000.0).unwrap()).unwrap();
    for (lo, hi) in [
        (0.0, 0.0),
        (5.0, 1.0),
        (f64::NAN, 1.0),
        (0.0, f64::INFINITY),
    ] {
        match gen.generate(0, 0, lo, hi) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "x_hi"),
            other => panic!("{other:?}"),
        }
    }
    // The smallest accepted road length works.
    assert!(RandomRoad::new(spec, 4.0 / spec.n_min).is_ok());
}

#[test]
fn grid_sizes_are_smooth_and_fine_enough() {
    // Compared with a brute-force search for the smallest 2^a 3^b 5^c >= n.
    let brute = |n: usize| {
        (n..)
            .find(|&m| {
                let mut r = m;
                for p in [2, 3, 5] {
                    while r % p == 0 {
                        r /= p;
                    }
                }
                r == 1
            })
            .unwrap()
    };
    for n in [1, 7, 22_640, 90_560, 100_001, 1 << 20] {
        assert_eq!(smooth_at_least(n), brute(n), "n={n}");
    }
    let road = RandomRoad::new(
        Iso8608::iso(RoadClass::C, Coherence::Independent).unwrap(),
        1000.0,
    )
    .unwrap();
    assert!(road.grid_dx() <= 1.0 / (GRID_PER_WAVELENGTH * 2.83));
    assert!(road.grid_len() >= 4 * (road.lines().end() + 1));
}

#[test]
#[ignore = "timing; run with --ignored --nocapture in release"]
fn time_per_road() {
    let spec = Iso8608::iso(RoadClass::C, Coherence::Isotropic { track_width: 1.5 }).unwrap();
    let mut gen =
        Iso8608Generator::new(RandomRoad::new(spec, DEFAULT_ROAD_LENGTH).unwrap()).unwrap();
    let (mut lines, mut p) = (RoadLines::default(), TwoTrackProfile::default());
    let roads = 2000;
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for r in 0..roads {
        gen.generate_into(1, r, -3.2, 220.1, &mut lines, &mut p)
            .unwrap();
        acc += p.left[100];
    }
    let per = t.elapsed().as_secs_f64() / roads as f64;
    println!(
        "{} samples of {} grid points, {} lines: {:.3} ms per road (acc {acc:e})",
        p.len(),
        gen.road().grid_len(),
        lines.left.len(),
        per * 1e3,
    );
}
