//! The statistics over a set of scenes (the paper's section 7: minimum,
//! maximum, average and variance), and the geometric mean of ratios with
//! a bootstrap interval.

use serde::Serialize;

/// The paper's four statistics of one measure over the scenes where it is
/// known.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    pub n: usize,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub mean: Option<f64>,
    /// The sample variance, with n - 1 (`None` below two scenes): the
    /// scenes are a sample of the scenes an RSA may meet. The paper says
    /// "variance" and does not say which.
    pub variance: Option<f64>,
}

pub fn summary(xs: &[f64]) -> Summary {
    let n = xs.len();
    let mean = (n > 0).then(|| xs.iter().sum::<f64>() / n as f64);
    let variance = mean
        .filter(|_| n > 1)
        .map(|m| xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64);
    Summary {
        n,
        min: xs.iter().copied().reduce(f64::min),
        max: xs.iter().copied().reduce(f64::max),
        mean,
        variance,
    }
}

/// Resamples of the bootstrap, and its seed: the same inputs give the same
/// interval.
pub const RESAMPLES: usize = 2000;
pub const SEED: u64 = 0x5eed_2000;
/// The interval's coverage.
pub const COVERAGE: f64 = 0.90;

/// The geometric mean of ratios over scenes and its bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GeoMean {
    /// Scenes whose ratio is positive and finite (the others have no
    /// logarithm: a measure 0 for one RSA, N_EE / N_E of a BVH).
    pub n: usize,
    pub geomean: Option<f64>,
    /// Percentile interval of the geometric means of the scenes drawn
    /// again with replacement.
    pub interval: Option<[f64; 2]>,
}

/// splitmix64: a small seeded generator, enough to draw indices.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The geometric mean of the positive finite `ratios`, with a
/// [`COVERAGE`] bootstrap interval of [`RESAMPLES`] resamples.
pub fn geomean(ratios: &[f64]) -> GeoMean {
    let logs: Vec<f64> = ratios
        .iter()
        .filter(|r| r.is_finite() && **r > 0.0)
        .map(|r| r.ln())
        .collect();
    let n = logs.len();
    if n == 0 {
        return GeoMean {
            n,
            geomean: None,
            interval: None,
        };
    }
    let mean = |xs: &mut dyn Iterator<Item = f64>| xs.sum::<f64>() / n as f64;
    let g = mean(&mut logs.iter().copied()).exp();
    let mut rng = SplitMix(SEED);
    let mut means: Vec<f64> = (0..RESAMPLES)
        .map(|_| mean(&mut (0..n).map(|_| logs[rng.below(n)])))
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    let tail = (1.0 - COVERAGE) / 2.0;
    GeoMean {
        n,
        geomean: Some(g),
        interval: Some([at(tail).exp(), at(1.0 - tail).exp()]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_is_the_sample_statistics() {
        let s = summary(&[1.0, 2.0, 6.0]);
        assert_eq!((s.min, s.max, s.mean), (Some(1.0), Some(6.0), Some(3.0)));
        // ((1-3)^2 + (2-3)^2 + (6-3)^2) / 2
        assert_eq!(s.variance, Some(7.0));
        assert_eq!(summary(&[4.0]).variance, None);
        assert_eq!(summary(&[]).mean, None);
    }

    #[test]
    fn geomean_skips_what_has_no_logarithm_and_brackets_itself() {
        let g = geomean(&[2.0, 8.0, 0.0, f64::INFINITY]);
        assert_eq!(g.n, 2);
        assert!((g.geomean.unwrap() - 4.0).abs() < 1e-12);
        let [lo, hi] = g.interval.unwrap();
        assert!(
            (2.0..=4.0).contains(&lo) && (4.0..=8.0).contains(&hi),
            "{lo} {hi}"
        );
        assert_eq!(g, geomean(&[2.0, 8.0]), "seeded: the same interval");
        assert_eq!(geomean(&[0.0]).geomean, None);
    }
}
