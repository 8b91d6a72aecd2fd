//! Statistics of repeated measurements, one copy for the chart, the benchmarks and `illume
//! profile`: the median, the percentiles (the engine's, which its image comparison needs too), a
//! sample's [`Summary`], bootstrap confidence intervals, and the ratios an A/B comparison reports
//! ([`paired_ratio`], [`unpaired_ratio`]).
//!
//! Every interval is a percentile bootstrap (Efron & Tibshirani, "An Introduction to the
//! Bootstrap", 1993, ch. 13): [`BOOTSTRAP_RESAMPLES`] resamples drawn with replacement by a
//! SplitMix64 generator from [`BOOTSTRAP_SEED`], so the same samples give the same interval on
//! every run and machine.

pub use illume::compare::percentile;
use illume::random::SplitMix64;

/// Resamples per bootstrap interval: the 2.5 % and 97.5 % points of 10 000 resampled statistics
/// sit on ranks 250 and 9750, whose Monte-Carlo error is a small fraction of the interval's width.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;
/// The generator's seed (any fixed value; this one is the first 64 bits of π's fraction).
pub const BOOTSTRAP_SEED: u64 = 0x243F_6A88_85A3_08D3;
/// Below this many samples no interval is given: a bootstrap of 1–4 values says little.
pub const MIN_INTERVAL_SAMPLES: usize = 5;

/// The median: the middle value, or the mean of the two middle values of an even count. A NaN
/// anywhere makes the median NaN, so a failed measurement shows instead of being sorted away; no
/// values give NaN.
pub fn median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.into_iter().collect();
    median_in_place(&mut v)
}

/// [`median`], reordering `v` (a selection, not a sort: the bootstrap takes 10 000 of them).
fn median_in_place(v: &mut [f64]) -> f64 {
    if v.is_empty() || v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    let n = v.len();
    let (below, upper, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let upper = *upper;
    if n % 2 == 1 {
        upper
    } else {
        0.5 * (below.iter().copied().fold(f64::NEG_INFINITY, f64::max) + upper)
    }
}

/// What `illume profile` reports of one quantity's samples (ms).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    pub n: usize,
    pub median: f64,
    pub p10: f64,
    pub p90: f64,
    pub min: f64,
    pub max: f64,
    /// The mean: shares of a frame are ratios of means, which add up (medians do not).
    pub mean: f64,
    /// Bootstrap 95 % confidence interval of the median; None below [`MIN_INTERVAL_SAMPLES`]
    /// samples or with a NaN among them.
    pub median_ci95: Option<[f64; 2]>,
}

impl Summary {
    /// Summarises `values`; every field is NaN (and n 0) for no values.
    pub fn of(values: &[f64]) -> Summary {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let nan = sorted.iter().any(|x| x.is_nan());
        let pick = |q| if nan { f64::NAN } else { percentile(&sorted, q) };
        Summary {
            n: values.len(),
            median: median(values.iter().copied()),
            p10: pick(0.1),
            p90: pick(0.9),
            min: pick(0.0),
            max: pick(1.0),
            mean: if values.is_empty() { f64::NAN } else { values.iter().sum::<f64>() / values.len() as f64 },
            median_ci95: median_ci95(values),
        }
    }
}

/// Fills `out` with a resample of `values` (with replacement).
fn resample(rng: &mut SplitMix64, values: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend((0..values.len()).map(|_| values[rng.below(values.len())]));
}

/// The 2.5 % and 97.5 % points of `statistics` (reordered).
fn interval(statistics: &mut [f64]) -> Option<[f64; 2]> {
    if statistics.iter().any(|s| !s.is_finite()) {
        return None;
    }
    statistics.sort_by(f64::total_cmp);
    Some([percentile(statistics, 0.025), percentile(statistics, 0.975)])
}

/// Bootstrap 95 % confidence interval of the median of `values`; None below
/// [`MIN_INTERVAL_SAMPLES`] values or where any value is not finite.
pub fn median_ci95(values: &[f64]) -> Option<[f64; 2]> {
    if values.len() < MIN_INTERVAL_SAMPLES || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut rng = SplitMix64::new(BOOTSTRAP_SEED);
    let mut buf = Vec::with_capacity(values.len());
    let mut medians: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            resample(&mut rng, values, &mut buf);
            median_in_place(&mut buf)
        })
        .collect();
    interval(&mut medians)
}

/// A paired comparison: per pair i the ratio bᵢ / aᵢ of two measurements taken side by side.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairedRatio {
    pub pairs: usize,
    /// The median of the per-pair ratios B / A (< 1: B is faster). NaN where a pair has a zero,
    /// negative or non-finite time.
    pub median: f64,
    /// Bootstrap 95 % interval of that median (pairs resampled).
    pub ci95: Option<[f64; 2]>,
    /// Pairs where B took less time than A, more time, and the same.
    pub b_faster: usize,
    pub a_faster: usize,
    pub ties: usize,
}

impl PairedRatio {
    /// Whether the interval lies wholly above or below 1: the difference is detected.
    pub fn excludes_one(&self) -> bool {
        self.ci95.is_some_and(|[lo, hi]| lo > 1.0 || hi < 1.0)
    }
}

/// The paired ratio of `b` against `a` (the same length: element i of each is pair i).
pub fn paired_ratio(a: &[f64], b: &[f64]) -> PairedRatio {
    assert_eq!(a.len(), b.len(), "paired samples come in pairs");
    let valid = |x: f64| x.is_finite() && x > 0.0;
    let ratios: Vec<f64> = a.iter().zip(b).map(|(&a, &b)| if valid(a) && valid(b) { b / a } else { f64::NAN }).collect();
    PairedRatio {
        pairs: ratios.len(),
        median: median(ratios.iter().copied()),
        ci95: median_ci95(&ratios),
        b_faster: a.iter().zip(b).filter(|(a, b)| b < a).count(),
        a_faster: a.iter().zip(b).filter(|(a, b)| b > a).count(),
        ties: a.iter().zip(b).filter(|(a, b)| a == b).count(),
    }
}

/// Two runs measured apart (not paired): the ratio of their medians, median(B) / median(A).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UnpairedRatio {
    pub a_samples: usize,
    pub b_samples: usize,
    pub ratio: f64,
    /// Bootstrap 95 % interval of the ratio of medians, A and B resampled independently. It only
    /// covers the noise within each run: drift between the runs is not in it.
    pub ci95: Option<[f64; 2]>,
}

impl UnpairedRatio {
    pub fn excludes_one(&self) -> bool {
        self.ci95.is_some_and(|[lo, hi]| lo > 1.0 || hi < 1.0)
    }
}

/// The unpaired ratio of `b` against `a`.
pub fn unpaired_ratio(a: &[f64], b: &[f64]) -> UnpairedRatio {
    let ratio = median(b.iter().copied()) / median(a.iter().copied());
    let enough = |v: &[f64]| v.len() >= MIN_INTERVAL_SAMPLES && v.iter().all(|x| x.is_finite() && *x > 0.0);
    let ci95 = (enough(a) && enough(b)).then(|| {
        let mut rng = SplitMix64::new(BOOTSTRAP_SEED);
        let (mut ra, mut rb) = (Vec::with_capacity(a.len()), Vec::with_capacity(b.len()));
        let mut ratios: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
            .map(|_| {
                resample(&mut rng, a, &mut ra);
                resample(&mut rng, b, &mut rb);
                median_in_place(&mut rb) / median_in_place(&mut ra)
            })
            .collect();
        interval(&mut ratios)
    });
    UnpairedRatio { a_samples: a.len(), b_samples: b.len(), ratio, ci95: ci95.flatten() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median([3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median([4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median([7.0]), 7.0);
        assert_eq!(median([5.0, -1.0]), 2.0);
        assert_eq!(median([f64::INFINITY, 1.0, 2.0]), 2.0);
        assert_eq!(median([6.0, 5.0, 4.0, 3.0, 2.0, 1.0]), 3.5);
    }

    #[test]
    fn median_of_nothing_or_with_nan_is_nan() {
        assert!(median([]).is_nan());
        assert!(median([1.0, f64::NAN, 2.0]).is_nan());
        assert!(median([f64::NAN]).is_nan());
    }

    #[test]
    fn summary_of_one_to_ten() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let s = Summary::of(&v);
        assert_eq!((s.n, s.median, s.min, s.max, s.mean), (10, 5.5, 1.0, 10.0, 5.5));
        // Nearest rank ⌊n·q⌋: p10 is the second value, p90 the tenth.
        assert_eq!((s.p10, s.p90), (2.0, 10.0));
        let [lo, hi] = s.median_ci95.unwrap();
        assert!(lo <= 5.5 && 5.5 <= hi && lo >= 1.0 && hi <= 10.0 && lo < hi, "{lo} {hi}");
        assert!(Summary::of(&[1.0, 2.0, 3.0, 4.0]).median_ci95.is_none());
        assert!(Summary::of(&[1.0, 2.0, f64::NAN, 4.0, 5.0, 6.0]).median.is_nan());
        assert!(Summary::of(&[]).mean.is_nan());
    }

    #[test]
    fn the_interval_is_reproducible_and_narrows_with_more_samples() {
        let noisy = |n: usize| -> Vec<f64> { (0..n).map(|i| 10.0 + ((i * 7919) % 101) as f64 / 50.0).collect() };
        let small = median_ci95(&noisy(20)).unwrap();
        assert_eq!(small, median_ci95(&noisy(20)).unwrap(), "fixed seed");
        let large = median_ci95(&noisy(2000)).unwrap();
        assert!(large[1] - large[0] < 0.5 * (small[1] - small[0]), "{small:?} {large:?}");
    }

    #[test]
    fn the_generator_is_uniform_enough() {
        let mut rng = SplitMix64::new(BOOTSTRAP_SEED);
        let mut counts = [0usize; 10];
        for _ in 0..100_000 {
            counts[rng.below(10)] += 1;
        }
        assert!(counts.iter().all(|&c| (9_500..10_500).contains(&c)), "{counts:?}");
    }

    /// A synthetic A/B run: A's frames drift slowly (±30 %, as the machine's speed does over
    /// minutes) and jitter frame to frame (±3 %); B is A times `factor` with its own jitter.
    fn drifting_pairs(pairs: usize, factor: f64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = SplitMix64::new(7);
        let mut jitter = || 1.0 + 0.06 * (rng.next_u64() as f64 / u64::MAX as f64 - 0.5);
        let drift = |i: usize| 1.0 + 0.3 * (i as f64 / 7.0).sin();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in 0..pairs {
            a.push(100.0 * drift(i) * jitter());
            b.push(100.0 * factor * drift(i) * jitter());
        }
        (a, b)
    }

    #[test]
    fn a_ten_percent_slowdown_is_detected_in_30_drifting_pairs_and_none_is_not() {
        let (a, b) = drifting_pairs(30, 1.10);
        let r = paired_ratio(&a, &b);
        assert!(r.excludes_one() && (r.median - 1.10).abs() < 0.03, "{r:?}");
        assert_eq!((r.a_faster, r.b_faster, r.ties), (30, 0, 0), "{r:?}");
        let (a, b) = drifting_pairs(30, 1.0);
        let r = paired_ratio(&a, &b);
        assert!(!r.excludes_one() && r.ci95.is_some(), "{r:?}");
        assert_eq!(r.a_faster + r.b_faster + r.ties, 30);
        // The same samples unpaired: the ±30 % drift swamps the 10 % change.
        let (a, b) = drifting_pairs(30, 1.10);
        let u = unpaired_ratio(&a, &b);
        assert!(!u.excludes_one() && (u.ratio - 1.1).abs() < 0.2, "{u:?}");
    }

    #[test]
    fn unpaired_ratio_of_separated_runs() {
        let a: Vec<f64> = (0..40).map(|i| 50.0 + (i % 5) as f64).collect();
        let b: Vec<f64> = a.iter().map(|x| 2.0 * x).collect();
        let u = unpaired_ratio(&a, &b);
        assert_eq!(u.ratio, 2.0);
        assert!(u.excludes_one(), "{u:?}");
        assert!(unpaired_ratio(&a, &b[..3]).ci95.is_none());
    }

    #[test]
    fn a_zero_or_nan_time_makes_the_ratio_nan_not_a_number_that_looks_real() {
        let a = [1.0, 2.0, 0.0, 4.0, 5.0, 6.0];
        let b = [1.0, 2.0, 3.0, 4.0, 5.0, f64::NAN];
        let r = paired_ratio(&a, &b);
        assert!(r.median.is_nan() && r.ci95.is_none() && !r.excludes_one(), "{r:?}");
    }
}
