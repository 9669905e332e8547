//! The exponent of a power law: `T = c N^alpha` fitted by least squares of
//! `log T` against `log N`.

use serde::Serialize;

/// A fitted power law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerLaw {
    pub alpha: f64,
    /// `c` of `T = c N^alpha`.
    pub coefficient: f64,
    /// Coefficient of determination of the fit in log-log space.
    pub r2: f64,
    pub points: usize,
}

/// The least-squares fit over the points with positive, finite `n` and
/// `t`; `None` with fewer than two such points at different `n`.
pub fn power_law(n: &[f64], t: &[f64]) -> Option<PowerLaw> {
    let pts: Vec<(f64, f64)> = n
        .iter()
        .zip(t)
        .filter(|(a, b)| a.is_finite() && b.is_finite() && **a > 0.0 && **b > 0.0)
        .map(|(a, b)| (a.ln(), b.ln()))
        .collect();
    let k = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let alpha = sxy / sxx;
    let r2 = if syy > 0.0 {
        (sxy * sxy) / (sxx * syy)
    } else {
        1.0
    };
    Some(PowerLaw {
        alpha,
        coefficient: (my - alpha * mx).exp(),
        r2,
        points: pts.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_power_law() {
        let n = [1e3, 1e4, 1e5, 1e6];
        let t: Vec<f64> = n.iter().map(|x: &f64| 2.0 * x.powf(0.25)).collect();
        let f = power_law(&n, &t).unwrap();
        assert!((f.alpha - 0.25).abs() < 1e-12);
        assert!((f.coefficient - 2.0).abs() < 1e-9);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        assert!(power_law(&[1.0], &[1.0]).is_none());
    }
}
