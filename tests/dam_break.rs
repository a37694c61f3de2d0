//! Dam break of Koshizuka & Oka at dx = L/40 against the peer codes and the experiments.

mod common;

use sphlab::run::RunOutput;
use sphlab::theory::experiments::{Dataset, Scaling, band, interpolate};

const L: f64 = 0.146;
const G: f64 = 9.81;

/// Front z/L at T = 0.769, 1.537, 2.323, 2.719 from the established SPH codes measured on this
/// kind of machine (shared/notes/peers.md: SPlisHSPlasH WCSPH and DFSPH, PySPH WCSPH, salva2d,
/// each at N = 40 and 80). They agree with each other within ~0.1: their mean is the consensus.
const PEERS: [(f64, [f64; 8]); 4] = [
    (
        0.769,
        [1.298, 1.326, 1.318, 1.366, 1.327, 1.334, 1.329, 1.345],
    ),
    (
        1.537,
        [2.025, 2.063, 2.046, 2.066, 2.020, 2.050, 2.060, 2.078],
    ),
    (
        2.323,
        [3.001, 3.049, 3.023, 3.045, 2.996, 2.983, 3.050, 3.069],
    ),
    (
        2.719,
        [3.554, 3.611, 3.577, 3.614, 3.546, 3.537, 3.603, 3.639],
    ),
];

#[test]
fn dam_break_front_and_left_wall_height_match_consensus_and_data() {
    let case = common::load("dam_break");
    assert!((case.dx() - L / 40.0).abs() < 1e-12);
    let scale = (2.0 * G / L).sqrt();
    // To T = 3.4, the latest time the front may reach the right wall, and on to τ = t·sqrt(g/L)
    // = 3.5, past the last height Martin & Moyce measured before the wave returns (3.44).
    let out = common::run_case(&case, 3.5 / (G / L).sqrt());
    common::assert_conserved(&out);
    left_wall_height_matches_martin_moyce(&out, case.dx());
    let front: Vec<(f64, f64)> = out
        .series
        .column("front")
        .unwrap()
        .into_iter()
        .map(|(t, z)| (t * scale, z / L))
        .collect();

    let mut report = String::from("T      z/L    consensus\n");
    for (t, peers) in PEERS {
        let z = interpolate(&front, t).unwrap();
        let consensus = peers.iter().sum::<f64>() / peers.len() as f64;
        report += &format!("{t:.3}  {z:.3}  {consensus:.3}\n");
        // Within 0.1 of the consensus: the spread of the peer codes themselves.
        assert!(
            (z - consensus).abs() < 0.1,
            "T = {t}: z/L = {z:.3}\n{report}"
        );
    }
    println!("{report}");

    // No more than 0.3 from the band the experimental datasets span, for 0.5 ≤ T ≤ 3.0. All
    // instantaneous-release codes run 0.2–0.3 ahead of the data (gate delay, peers.md).
    let datasets: Vec<&[(f64, f64)]> = case
        .references
        .iter()
        .map(|d| d.points.as_slice())
        .collect();
    assert_eq!(datasets.len(), 4);
    for &(t, z) in front.iter().filter(|(t, _)| (0.5..=3.0).contains(t)) {
        if let Some((lo, hi)) = band(&datasets, t) {
            let distance = (lo - z).max(z - hi).max(0.0);
            assert!(
                distance <= 0.3,
                "T = {t:.3}: z/L = {z:.3}, data band [{lo:.3}, {hi:.3}]"
            );
        }
    }

    // The front reaches the right wall (z = 4L, within half a spacing) between T = 2.8 and 3.4.
    let arrival = front
        .iter()
        .find(|&&(_, z)| z >= 4.0 - 0.5 * case.dx() / L)
        .map(|&(t, _)| t);
    let arrival = arrival.expect("the front reaches the right wall by T = 3.4");
    assert!(
        (2.8..=3.4).contains(&arrival),
        "arrival at T = {arrival:.3}"
    );
    println!("front reaches the right wall at T = {arrival:.3}");
}

/// The column's height at the left wall against Martin & Moyce (1952, Table 6), η = h/2L at
/// τ = t·sqrt(g/L). The largest error is 0.021 at L/40 and 0.020 at L/80 (0.030 while the walls'
/// continuity term was clipped for all water below ρ0, which kept the column too dense at the
/// wall; issue 14). This guards that error against regressions: 0.021 plus the probe's
/// resolution, half a spacing (the surface is where the interpolated fluid fraction crosses
/// 0.5), dx/(2·2L) = 0.006 at L/40.
fn left_wall_height_matches_martin_moyce(out: &RunOutput, dx: f64) {
    let table = Dataset::read(
        &common::root().join("cases/data/martin_moyce_1952_height_table6.csv"),
        "Martin & Moyce (1952), Table 6",
        "height_left",
        Scaling::Si,
    )
    .unwrap();
    let height: Vec<(f64, f64)> = out
        .series
        .column("height_left")
        .unwrap()
        .into_iter()
        .map(|(t, h)| (t * (G / L).sqrt(), h / (2.0 * L)))
        .collect();
    let tolerance = 0.021 + 0.5 * dx / (2.0 * L);
    let mut report = String::from("tau    eta    Martin & Moyce\n");
    let mut compared = 0;
    for &(tau, eta) in &table.points {
        let Some(sim) = interpolate(&height, tau) else {
            continue;
        };
        report += &format!("{tau:.2}  {sim:.3}  {eta:.3}\n");
        assert!(
            (sim - eta).abs() <= tolerance,
            "tau = {tau}: h/2L = {sim:.3}, measured {eta}, tolerance {tolerance:.3}\n{report}"
        );
        compared += 1;
    }
    println!("{report}");
    assert_eq!(compared, 14, "the run covers the table up to tau = 3.44");
}

/// Density stays within the weakly-compressible band. Before the impact on the right wall the
/// flow is smooth and Mach ≤ 0.1 keeps |ρ/ρ0 − 1| ≈ Ma² + ρ0 g H / (ρ0 c0²) ≈ 1%: assert 3%.
/// The impact itself is a water hammer, Δρ/ρ0 = u/c0 (acoustics of a normal impact), with u at
/// most Ritter's front speed 2 sqrt(g H) = 3.38 m/s: that bounds the whole run.
#[test]
fn dam_break_density_stays_in_band() {
    for (name, impact) in [("dam_break_obstacle", 0.12), ("dam_break", 0.25)] {
        let case = common::load(name);
        let before = common::run_case(&case, impact);
        common::assert_conserved(&before);
        assert!(
            before.summary.max_density_error < 0.03,
            "{name}: max |ρ/ρ0 − 1| = {} before the impact",
            before.summary.max_density_error
        );
        if name == "dam_break_obstacle" {
            // Through the impact on the obstacle and the jet's landing (t ≈ 0.3 s).
            let after = common::run_case(&case, 0.3);
            common::assert_conserved(&after);
            let ritter = 2.0 * (G * 2.0 * L).sqrt();
            let bound = ritter / case.c0();
            assert!(
                after.summary.max_density_error < bound,
                "{name}: max |ρ/ρ0 − 1| = {} through the impact, water-hammer bound {bound}",
                after.summary.max_density_error
            );
        }
    }
}
