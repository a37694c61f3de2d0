//! The entrapped bubble against resolution (the seed paper's Fig. 9: single-phase SPH
//! underestimates the air the plunging wave traps, less so with more particles). For each bubble
//! probe the study reports every run's enclosed area at `[study] bubble_at` and its largest, in
//! the dam-break papers' units (area / L²), and charts both against the particle count.

use crate::case::Case;
use crate::case::schema::ProbeKind;
use crate::probes::ProbeSeries;
use crate::theory::experiments::interpolate;

/// A bubble probe and how the study reads it.
#[derive(Clone, Debug)]
pub struct BubbleTarget {
    pub probe: String,
    /// The length the areas are divided by squared: the dam break's column width L.
    pub length: f64,
    /// The time [s] of the reported area, when the case's `[study]` names one.
    pub at: Option<f64>,
}

/// One run's bubble figures, areas in L².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BubbleRow {
    /// The area at the target's time (None: the run ended before it).
    pub at: Option<f64>,
    /// The largest area and when [s] (None: no sample with a number).
    pub largest: Option<(f64, f64)>,
}

/// The case's bubble probes.
pub fn targets(case: &Case) -> Vec<BubbleTarget> {
    let at = case.spec.study.as_ref().and_then(|s| s.bubble_at);
    case.spec
        .probes
        .iter()
        .filter(|p| p.kind == ProbeKind::Bubble)
        .map(|p| BubbleTarget {
            probe: p.name.clone(),
            length: case.dam_break_length(),
            at,
        })
        .collect()
}

impl BubbleTarget {
    /// The run's area series in L², samples without a number left out.
    pub fn series(&self, series: &ProbeSeries) -> Vec<(f64, f64)> {
        let l2 = self.length * self.length;
        series
            .column(&self.probe)
            .unwrap_or_default()
            .into_iter()
            .filter(|p| p.1.is_finite())
            .map(|(t, a)| (t, a / l2))
            .collect()
    }

    pub fn measure(&self, series: &ProbeSeries) -> BubbleRow {
        let pts = self.series(series);
        BubbleRow {
            at: self.at.and_then(|t| interpolate(&pts, t)),
            // The first sample of the largest value: when the bubble is biggest.
            largest: pts
                .iter()
                .fold(None, |best: Option<(f64, f64)>, &(t, a)| match best {
                    Some((_, b)) if b >= a => best,
                    _ => Some((t, a)),
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_at_a_time_and_the_largest_in_l_squared() {
        let target = BubbleTarget {
            probe: "bubble".into(),
            length: 0.5,
            at: Some(0.25),
        };
        // Areas in m²: 0, 0.01, 0.02 (the largest, twice), NaN (no water), 0.005.
        let series = ProbeSeries {
            names: vec!["front".into(), "bubble".into()],
            times: vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5],
            values: [0.0, 0.01, 0.02, 0.02, f64::NAN, 0.005]
                .iter()
                .map(|&a| vec![1.0, a])
                .collect(),
        };
        let row = target.measure(&series);
        // Between 0.2 and 0.3 s the area is 0.02 m² = 0.08 L².
        assert!((row.at.unwrap() - 0.08).abs() < 1e-12, "{row:?}");
        assert_eq!(row.largest, Some((0.2, 0.08)));
        // A time after the run's end reads nothing.
        let late = BubbleTarget {
            at: Some(0.6),
            ..target
        };
        assert_eq!(late.measure(&series).at, None);
    }
}
