//! Experimental datasets (`cases/data/*.csv`): `#` comment lines that give the provenance, one
//! header line, then numeric columns: time and one value (two columns, or the column a case
//! names), either in SI units or nondimensional.

use std::path::Path;

/// Acceleration of gravity used to make the dam-break data nondimensional, T = t·sqrt(2g/a).
pub const G: f64 = 9.81;

#[derive(Clone, Debug)]
pub struct Dataset {
    pub label: String,
    /// The probe it is compared with.
    pub probe: String,
    /// The file's comment lines, without the leading `#`.
    pub provenance: Vec<String>,
    /// (time, value) as stored in the file.
    pub points: Vec<(f64, f64)>,
    pub scaling: Scaling,
    /// Another code's result, not a measurement.
    pub numerical: bool,
}

/// How a dataset's numbers relate to seconds, metres and pascals.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Scaling {
    /// Seconds, and the probe's own unit.
    #[default]
    Si,
    /// The dam-break papers' form: (t·sqrt(2g/a), value/a) with the column width a [m].
    DamBreak { a: f64 },
    /// The impact papers' form: (t·sqrt(g/H), p/(ρ g H)) with the column height H [m].
    Impact { height: f64, rho: f64 },
}

impl Scaling {
    /// (time units per second, value units per SI unit): T = t·rate, value = v / scale.
    pub fn factors(self) -> (f64, f64) {
        match self {
            Scaling::Si => (1.0, 1.0),
            Scaling::DamBreak { a } => ((2.0 * G / a).sqrt(), a),
            Scaling::Impact { height, rho } => ((G / height).sqrt(), rho * G * height),
        }
    }

    /// A point in seconds and SI units in this form.
    pub fn nondimensional(self, t: f64, v: f64) -> (f64, f64) {
        let (rate, scale) = self.factors();
        (t * rate, v / scale)
    }
}

impl Dataset {
    /// Reads a dataset; the error says which line is wrong.
    pub fn read(path: &Path, label: &str, probe: &str, scaling: Scaling) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Self::parse(&text, &path.display().to_string(), label, probe, scaling)
    }

    /// Parses a two-column dataset's text; `name` says where it came from in errors.
    pub fn parse(
        text: &str,
        name: &str,
        label: &str,
        probe: &str,
        scaling: Scaling,
    ) -> Result<Self, String> {
        Self::parse_column(text, name, None, label, probe, scaling)
    }

    /// Parses the time (first column) and the column headed `column` (None: the file must have
    /// exactly two columns).
    pub fn parse_column(
        text: &str,
        name: &str,
        column: Option<&str>,
        label: &str,
        probe: &str,
        scaling: Scaling,
    ) -> Result<Self, String> {
        let mut provenance = Vec::new();
        let mut points = Vec::new();
        // (index of the value column, number of columns), from the header line.
        let mut layout: Option<(usize, usize)> = None;
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if let Some(comment) = line.strip_prefix('#') {
                provenance.push(comment.trim().to_string());
                continue;
            }
            if line.is_empty() {
                continue;
            }
            let Some((k, width)) = layout else {
                let headers: Vec<&str> = line.split(',').map(str::trim).collect();
                let k = match column {
                    None => 1,
                    Some(c) => {
                        headers
                            .iter()
                            .skip(1)
                            .position(|h| *h == c)
                            .ok_or_else(|| {
                                format!(
                                    "{name}:{}: no column {c:?}; the header has {}",
                                    n + 1,
                                    headers.join(", ")
                                )
                            })?
                            + 1
                    }
                };
                layout = Some((k, if column.is_some() { headers.len() } else { 2 }));
                continue;
            };
            let bad = || {
                let count = if width == 2 {
                    "two".to_string()
                } else {
                    format!("{width} comma-separated")
                };
                format!("{name}:{}: expected {count} numbers, found {line:?}", n + 1)
            };
            let cols: Vec<f64> = line
                .split(',')
                .map(|c| c.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| bad())?;
            if cols.len() != width || !cols[0].is_finite() || !cols[k].is_finite() {
                return Err(bad());
            }
            points.push((cols[0], cols[k]));
        }
        if points.is_empty() {
            return Err(format!("{name}: no data rows"));
        }
        Ok(Self {
            label: label.to_string(),
            probe: probe.to_string(),
            provenance,
            points,
            scaling,
            numerical: false,
        })
    }

    /// Some(a): the dataset is in the dam-break papers' form with column width a.
    pub fn length_scale(&self) -> Option<f64> {
        match self.scaling {
            Scaling::DamBreak { a } => Some(a),
            _ => None,
        }
    }

    /// The points in seconds and SI units.
    pub fn si_points(&self) -> Vec<(f64, f64)> {
        let (rate, scale) = self.scaling.factors();
        self.points
            .iter()
            .map(|&(t, v)| (t / rate, v * scale))
            .collect()
    }
}

/// Linear interpolation of a series sorted by its first column; None outside its range.
pub fn interpolate(series: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = series.partition_point(|&(t, _)| t < x);
    if k == 0 {
        return (series.first()?.0 == x).then(|| series[0].1);
    }
    let (t1, v1) = *series.get(k)?;
    let (t0, v0) = series[k - 1];
    Some(v0 + (v1 - v0) * (x - t0) / (t1 - t0))
}

/// The band the datasets span at x: (min, max) over those that cover x.
pub fn band(datasets: &[&[(f64, f64)]], x: f64) -> Option<(f64, f64)> {
    let values: Vec<f64> = datasets.iter().filter_map(|d| interpolate(d, x)).collect();
    if values.is_empty() {
        return None;
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some((lo, hi))
}

/// The front position z/L at which a dam-break run is aligned in time with a dataset: Z = 2,
/// where the front has run one column width. It lies past the first acceleration (which a
/// lifting gate shapes) and before the end wall of the usual 4L tank, and every shipped
/// dataset has points on both sides of it, so the delay is interpolated, never extrapolated.
pub const FRONT_ALIGNED_AT: f64 = 2.0;

/// The first time at which a (time, value) series reaches `level`, interpolated linearly
/// between the two samples that straddle it. None when the series never reaches it, or starts
/// beyond it (where it got there is not in the series). Non-finite samples are stepped over.
pub fn time_at(series: &[(f64, f64)], level: f64) -> Option<f64> {
    let mut finite = series.iter().copied().filter(|p| p.1.is_finite());
    let (mut t0, mut v0) = finite.next()?;
    if v0 >= level {
        return (v0 == level).then_some(t0);
    }
    for (t1, v1) in finite {
        if v1 >= level {
            return Some(t0 + (t1 - t0) * (level - v0) / (v1 - v0));
        }
        (t0, v0) = (t1, v1);
    }
    None
}

/// The points of `data` (time, front) whose front position the simulated front `sim` also
/// reaches in its run ([`time_at`] finds it): the Z range both cover, as the data sample it.
/// Each comes with the time the simulation first reaches that position: (T_data, T_sim, Z).
pub fn front_common_points(sim: &[(f64, f64)], data: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
    data.iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .filter_map(|&(t, z)| Some((t, time_at(sim, z)?, z)))
        .collect()
}

/// Least-squares slope dz/dt of z against t; None with fewer than two distinct times.
fn slope(pts: impl Iterator<Item = (f64, f64)> + Clone) -> Option<f64> {
    let n = pts.clone().count() as f64;
    let mt = pts.clone().map(|p| p.0).sum::<f64>() / n;
    let mz = pts.clone().map(|p| p.1).sum::<f64>() / n;
    let stt: f64 = pts.clone().map(|p| (p.0 - mt).powi(2)).sum();
    let stz: f64 = pts.map(|p| (p.0 - mt) * (p.1 - mz)).sum();
    (n >= 2.0 && stt > 1e-12).then(|| stz / stt)
}

/// The front's speed against a dataset's, which no time origin changes: the least-squares
/// slope dZ/dT of Z against T over the dataset's points in the Z range both cover
/// ([`front_common_points`]), the run's slope taken at the same Z values (the times at which
/// the run first reaches each) divided by the data's. So both fits weigh the same stretch of
/// the front the same way: a run that is the dataset shifted in time reads exactly 1, one that
/// runs s times as fast reads s. None with fewer than two such points.
pub fn front_speed_ratio(sim: &[(f64, f64)], data: &[(f64, f64)]) -> Option<f64> {
    let pts = front_common_points(sim, data);
    let run = slope(pts.iter().map(|p| (p.1, p.2)))?;
    let measured = slope(pts.iter().map(|p| (p.0, p.2)))?;
    (measured > 0.0).then(|| run / measured)
}

/// The delay ΔT that aligns the run with the dataset at front position `z`: the time the data
/// reach it minus the time the run does, each interpolated linearly between its samples
/// ([`time_at`]), never fitted. Positive: the run gets there first (it is ahead). None when
/// either does not reach `z` within its points.
pub fn front_delay(sim: &[(f64, f64)], data: &[(f64, f64)], z: f64) -> Option<f64> {
    Some(time_at(data, z)? - time_at(sim, z)?)
}

/// The largest distance |Z_run(T − ΔT) − Z_data| in z/L between the run delayed by `delay`
/// and the data, at the dataset's points in the Z range both cover ([`front_common_points`])
/// whose time the delayed run covers; the run interpolated linearly to each. None when no point
/// can be compared.
pub fn aligned_max_distance(sim: &[(f64, f64)], data: &[(f64, f64)], delay: f64) -> Option<f64> {
    front_common_points(sim, data)
        .iter()
        .filter_map(|&(t, _, z)| Some((interpolate(sim, t - delay)? - z).abs()))
        .filter(|d| d.is_finite())
        .fold(None, |m, d| Some(m.map_or(d, |m: f64| m.max(d))))
}

/// A front against one dataset with the experiment's unknown time origin taken out: the speed
/// ratio, and the delay at one front position with the largest distance after it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrontMatch {
    /// [`front_speed_ratio`].
    pub speed_ratio: Option<f64>,
    /// [`front_delay`] at the alignment position.
    pub delay: Option<f64>,
    /// [`aligned_max_distance`] after that delay.
    pub aligned_max: Option<f64>,
}

/// [`FrontMatch`] of `sim` against `data`, aligned at front position `z`.
pub fn front_match(sim: &[(f64, f64)], data: &[(f64, f64)], z: f64) -> FrontMatch {
    let delay = front_delay(sim, data, z);
    FrontMatch {
        speed_ratio: front_speed_ratio(sim, data),
        delay,
        aligned_max: delay.and_then(|d| aligned_max_distance(sim, data, d)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_band() {
        let a = [(0.0, 0.0), (1.0, 2.0), (2.0, 2.0)];
        let b = [(0.5, 3.0), (1.5, 5.0)];
        assert_eq!(interpolate(&a, 0.5), Some(1.0));
        assert_eq!(interpolate(&a, 0.0), Some(0.0));
        assert_eq!(interpolate(&a, 2.5), None);
        assert_eq!(band(&[&a, &b], 1.0), Some((2.0, 4.0)));
        assert_eq!(band(&[&a, &b], 1.8), Some((2.0, 2.0)));
        assert_eq!(band(&[&a, &b], 3.0), None);
    }

    #[test]
    fn a_named_column_of_a_wider_file() {
        let text = "# provenance\nT,exp,sph\n1.0,0.5,0.6\n2.0,0.7,0.8\n";
        let impact = Scaling::Impact {
            height: 0.6,
            rho: 1000.0,
        };
        let d = Dataset::parse_column(text, "f.csv", Some("sph"), "", "P1", impact).unwrap();
        assert_eq!(d.points, vec![(1.0, 0.6), (2.0, 0.8)]);
        assert_eq!(d.provenance, vec!["provenance".to_string()]);
        // T = t·sqrt(g/H), p/(ρ g H).
        let (t, p) = d.si_points()[0];
        assert!((t - (0.6 / G).sqrt()).abs() < 1e-12);
        assert!((p - 0.6 * 1000.0 * G * 0.6).abs() < 1e-9);
        let missing = Dataset::parse_column(text, "f.csv", Some("vof"), "", "P1", impact);
        assert!(
            missing
                .unwrap_err()
                .contains("no column \"vof\"; the header has T, exp, sph")
        );
        // Without a column, a file must have exactly two.
        assert!(Dataset::parse(text, "f.csv", "", "P1", Scaling::Si).is_err());
        let short = "T,exp,sph\n1.0,0.5\n";
        let err = Dataset::parse_column(short, "f.csv", Some("sph"), "", "P1", impact);
        assert!(err.unwrap_err().contains("f.csv:2: expected 3"));
    }
}
