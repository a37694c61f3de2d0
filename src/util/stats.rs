//! Statistics of measured series.

/// Least-squares fit of y = c · x^p on log–log axes; returns (p, c). None with fewer than two
/// distinct x (points with x or y ≤ 0 or not finite are left out: they have no logarithm).
pub fn fit_power_law(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|&(x, y)| (x.ln(), y.ln()))
        .collect();
    let (p, ln_c) = fit_line(&pts)?;
    Some((p, ln_c.exp()))
}

/// Least-squares line y = a + b·x; returns (b, a). None with fewer than two distinct x.
pub fn fit_line(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if pts.len() < 2 || sxx <= 1e-12 {
        return None;
    }
    let b = sxy / sxx;
    Some((b, my - b * mx))
}

/// The median; NaN for no values.
pub fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_law_fit_recovers_exponent_and_prefactor() {
        let pts: Vec<(f64, f64)> = [5e3, 2e4, 8e4].iter().map(|&n| (n, 3e-7 * n)).collect();
        let (p, c) = fit_power_law(&pts).unwrap();
        assert!((p - 1.0).abs() < 1e-12 && (c / 3e-7 - 1.0).abs() < 1e-9);
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 4.0].iter().map(|&n| (n, n * n)).collect();
        assert!((fit_power_law(&pts).unwrap().0 - 2.0).abs() < 1e-12);
        assert_eq!(fit_power_law(&[(5e3, 1.0)]), None);
        assert_eq!(fit_power_law(&[(5e3, 1.0), (5e3, 2.0)]), None);
        // Scatter about the law: the least-squares slope of two points each side.
        let noisy = [(1.0, 1.0), (1.0, 4.0), (10.0, 100.0), (10.0, 400.0)];
        assert!((fit_power_law(&noisy).unwrap().0 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn medians() {
        assert_eq!(median([3.0, 1.0, 2.0].into_iter()), 2.0);
        assert_eq!(median([4.0, 1.0, 2.0, 3.0].into_iter()), 2.5);
        assert!(median(std::iter::empty()).is_nan());
    }
}
