//! Buchner's impact dam break (`cases/dam_break_impact.toml`) at H/40 against the pressures
//! measured on the far wall (Buchner 2002), in the papers' form p/(ρgH) against T = t·sqrt(g/H).

mod common;

use sphlab::study::metrics::{first_crossing, peak_in, rms_to_points};

#[test]
fn impact_pressures_against_buchner() {
    let case = common::load("dam_break_impact");
    let (h, g, rho) = (0.6, 9.81, 1000.0);
    assert!((case.dx() - h / 40.0).abs() < 1e-12);
    let out = common::run_case(&case, 7.5 / (g / h).sqrt());
    common::assert_conserved(&out);
    let nondim = |name: &str| -> Vec<(f64, f64)> {
        let column = out.series.column(name).unwrap();
        column
            .into_iter()
            .map(|(t, p)| (t * (g / h).sqrt(), p / (rho * g * h)))
            .collect()
    };
    let measured = |probe: &str| {
        case.references
            .iter()
            .find(|d| d.probe == probe && !d.numerical)
            .unwrap()
            .points
            .clone()
    };
    let in_window = |d: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        d.into_iter()
            .filter(|&(t, _)| (2.0..=7.3).contains(&t))
            .collect()
    };
    let (p1, p2) = (nondim("P1"), nondim("P2"));
    let (m1, m2) = (measured("P1"), measured("P2"));
    let rms1 = rms_to_points(&p1, &in_window(m1.clone())).unwrap();
    let rms2 = rms_to_points(&p2, &in_window(m2.clone())).unwrap();
    let rise = first_crossing(&p1, 0.3).unwrap();
    let rise_measured = first_crossing(&m1, 0.3).unwrap();
    let (peak_t, peak) = peak_in(&p1, (5.3, 7.3)).unwrap();
    let report = format!(
        "P1: RMS {rms1:.3}, rise above 0.3 at T = {rise:.3} (measured {rise_measured:.3}), \
         second peak {peak:.2} at T = {peak_t:.2}; P2: RMS {rms2:.3}"
    );
    eprintln!("{report}");

    // The load's first rise. Marrone et al.'s δ-SPH rises 0.03-0.06 after the measurement, and
    // the measurement itself climbs from 0.12 to 0.56 within ΔT = 0.2 (T = 2.5-2.7): allow that
    // rise's half-width plus the δ-SPH offset, 0.15.
    assert!((rise - rise_measured).abs() < 0.15, "{report}");
    // RMS to the measurement over T in [2, 7.3]: 0.336 today, against 0.16-0.19 for Marrone et
    // al.'s δ-SPH, which issue 15 aims for. Most of the difference is the pressure under the
    // run-up (T = 3-5), about 0.37 here against 0.55 measured, and the acoustic ringing of
    // weakly-compressible water (±0.3 at c0 = 20·sqrt(gH)); this guards today's figure against
    // regressions with a margin of 0.025, a tenth of that ringing's RMS.
    assert!(rms1 < 0.36, "{report}");
    // P2, high on the wall, sees water only while the run-up passes (T = 4.5-6.2): 0.073 today,
    // δ-SPH 0.04-0.08; the same margin.
    assert!(rms2 < 0.1, "{report}");
    // The plunging wave that falls back from the run-up hits near P1 again: measured 0.88 at
    // T = 5.83, δ-SPH 0.90-0.96 at T = 6.3-6.4. Without air to cushion it, single-phase SPH
    // overshoots rather than misses it: the peak must be there, at least as high as measured.
    assert!(peak > 0.88, "{report}");
}
