//! Statistics of repeated measurements: the one median of the chart, the benchmarks and
//! `illume profile`, and the percentiles (the engine's, which its image comparison needs too).

pub use illume::compare::percentile;

/// The median: the middle value, or the mean of the two middle values of an even count. A NaN
/// anywhere makes the median NaN, so a failed measurement shows instead of being sorted away; no
/// values give NaN.
pub fn median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.into_iter().collect();
    if v.is_empty() || v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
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
    }

    #[test]
    fn median_of_nothing_or_with_nan_is_nan() {
        assert!(median([]).is_nan());
        assert!(median([1.0, f64::NAN, 2.0]).is_nan());
        assert!(median([f64::NAN]).is_nan());
    }
}
