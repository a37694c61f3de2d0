//! Viridis, the perceptually uniform colour map of matplotlib (van der Walt & Smith 2015),
//! from 16 evenly spaced control points, linearly interpolated in sRGB.

/// Viridis at u = k/15, k = 0..=15, as sRGB bytes (the 16-colour viridis palette, #440154 to
/// #FDE725).
const VIRIDIS: [[u8; 3]; 16] = [
    [68, 1, 84],
    [72, 26, 108],
    [71, 47, 125],
    [65, 68, 135],
    [57, 86, 140],
    [49, 104, 142],
    [42, 120, 142],
    [35, 136, 142],
    [31, 152, 139],
    [34, 168, 132],
    [53, 183, 121],
    [84, 197, 104],
    [122, 209, 81],
    [165, 219, 54],
    [210, 226, 27],
    [253, 231, 37],
];

/// The colour of `u` in [0, 1] (clamped; NaN maps to 0).
pub fn viridis(u: f64) -> [u8; 3] {
    let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
    let last = VIRIDIS.len() - 1;
    let s = u * last as f64;
    let k = (s.floor() as usize).min(last - 1);
    let f = s - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    std::array::from_fn(|c| (a[c] as f64 + f * (b[c] as f64 - a[c] as f64)).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_clamping() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        // matplotlib's viridis(0.5) is (33, 145, 140).
        let mid = viridis(0.5);
        assert!(
            mid.iter()
                .zip([33, 145, 140])
                .all(|(&a, b)| (a as i32 - b).abs() <= 6)
        );
    }

    #[test]
    fn lightness_increases_monotonically() {
        // Perceptual uniformity implies a monotonic luminance ramp.
        let luma = |c: [u8; 3]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut last = -1.0;
        for i in 0..=100 {
            let l = luma(viridis(i as f64 / 100.0));
            assert!(l > last, "at {i}: {l} <= {last}");
            last = l;
        }
    }
}
