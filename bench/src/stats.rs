//! Latency statistics: nearest-rank percentiles over a set of samples.

use serde::Serialize;

/// The `p`-th percentile (0 < p ≤ 100) of `sorted` (ascending), nearest-rank method:
/// the smallest sample with at least `p`% of the samples at or below it. `None` for an
/// empty set or a `p` outside (0, 100].
pub fn percentile(sorted: &[u64], p: f64) -> Option<u64> {
    if sorted.is_empty() || !(p > 0.0 && p <= 100.0) {
        return None;
    }
    let rank = (p / 100.0 * sorted.len() as f64).ceil() as usize;
    sorted.get(rank.clamp(1, sorted.len()) - 1).copied()
}

/// Summary of a set of durations [ns].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Number of samples.
    pub n: usize,
    /// Median [ns].
    pub p50_ns: u64,
    /// 99th percentile [ns].
    pub p99_ns: u64,
    /// Arithmetic mean [ns].
    pub mean_ns: f64,
    /// Smallest sample [ns].
    pub min_ns: u64,
    /// Largest sample [ns].
    pub max_ns: u64,
}

impl Summary {
    /// Summarises `samples` [ns] (sorted in place). `None` when there are none.
    pub fn of(samples: &mut [u64]) -> Option<Summary> {
        samples.sort_unstable();
        let n = samples.len();
        let sum: u128 = samples.iter().map(|&s| u128::from(s)).sum();
        Some(Summary {
            n,
            p50_ns: percentile(samples, 50.0)?,
            p99_ns: percentile(samples, 99.0)?,
            mean_ns: sum as f64 / n as f64,
            min_ns: *samples.first()?,
            max_ns: *samples.last()?,
        })
    }
}

/// `a / b`, `None` when `b` is zero.
pub fn ratio(a: f64, b: f64) -> Option<f64> {
    (b != 0.0).then(|| a / b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_on_one_to_hundred() {
        let v: Vec<u64> = (1..=100).collect();
        assert_eq!(percentile(&v, 50.0), Some(50));
        assert_eq!(percentile(&v, 99.0), Some(99));
        assert_eq!(percentile(&v, 100.0), Some(100));
        assert_eq!(percentile(&v, 0.5), Some(1));
    }

    #[test]
    fn small_sets() {
        assert_eq!(percentile(&[7], 50.0), Some(7));
        assert_eq!(percentile(&[7], 99.0), Some(7));
        // Two samples: the median is the lower one (rank ceil(1.0) = 1).
        assert_eq!(percentile(&[1, 9], 50.0), Some(1));
        assert_eq!(percentile(&[1, 9], 99.0), Some(9));
        // Ten samples: p99 is the largest.
        let v: Vec<u64> = (0..10).collect();
        assert_eq!(percentile(&v, 99.0), Some(9));
    }

    #[test]
    fn empty_and_out_of_range() {
        assert_eq!(percentile(&[], 50.0), None);
        assert_eq!(percentile(&[1, 2], 0.0), None);
        assert_eq!(percentile(&[1, 2], 101.0), None);
        assert_eq!(percentile(&[1, 2], f64::NAN), None);
        assert!(Summary::of(&mut []).is_none());
    }

    #[test]
    fn summary_sorts_and_averages() {
        let mut v = vec![5, 1, 4, 2, 3];
        let s = Summary::of(&mut v).expect("non-empty");
        assert_eq!(v, [1, 2, 3, 4, 5]);
        assert_eq!(
            (s.n, s.p50_ns, s.p99_ns, s.min_ns, s.max_ns),
            (5, 3, 5, 1, 5)
        );
        assert!((s.mean_ns - 3.0).abs() < 1e-12);
    }

    #[test]
    fn ratio_guards_zero() {
        assert_eq!(ratio(3.0, 2.0), Some(1.5));
        assert_eq!(ratio(1.0, 0.0), None);
    }
}
