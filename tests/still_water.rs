//! Hydrostatics: the sloshing tank at rest must stay at rest (issue: solver core).

mod common;

#[test]
fn still_water_stays_at_rest_with_hydrostatic_pressure() {
    let case = common::load("still_water");
    assert_eq!(case.dx(), 0.005);
    let out = common::run_case(&case, 1.0);
    common::assert_conserved(&out);
    let g: f64 = 9.81;
    let depth = 0.12;
    let rho0 = 1000.0;
    let dx = case.dx();

    // At rest: spurious currents below 1% of the long-wave speed sqrt(g H) = 1.085 m/s.
    let max_speed = common::max_speed(&out);
    assert!(
        max_speed < 0.01 * (g * depth).sqrt(),
        "max speed after 1 s: {max_speed} m/s"
    );

    // Pressure averaged over each particle layer follows rho0 g (H − y) within 2% of the bottom
    // pressure. The top two layers are excluded: there the kernel is truncated by the free
    // surface and SPH pressure is known to deviate (Adami et al. 2012, §4.1).
    let layers = (depth / dx).round() as usize;
    let mut sum = vec![(0.0, 0.0, 0usize); layers + 2];
    let fluid = &out.sim.fluid;
    for (x, p) in fluid.pos.iter().zip(&out.sim.pressures()) {
        let k = ((x.y / dx).floor().max(0.0) as usize).min(layers + 1);
        sum[k].0 += x.y;
        sum[k].1 += p;
        sum[k].2 += 1;
    }
    let bottom = rho0 * g * depth;
    for (k, &(ys, ps, n)) in sum.iter().enumerate().take(layers - 2) {
        assert!(n > 0, "layer {k} is empty");
        let (y, p) = (ys / n as f64, ps / n as f64);
        let expected = rho0 * g * (depth - y);
        assert!(
            (p - expected).abs() < 0.02 * bottom,
            "layer {k} at y = {y:.4}: p = {p:.1} Pa, hydrostatic {expected:.1} Pa"
        );
    }

    // The free surface stays within one particle spacing of 0.12 m at both probes, throughout.
    for name in ["y1", "y2"] {
        for (t, y) in out.series.column(name).unwrap() {
            assert!((y - depth).abs() < dx, "{name} = {y} m at t = {t} s");
        }
    }
    // Static water is compressed by rho0 g H / c0² ≈ 1% at the bottom; no more.
    assert!(out.summary.max_density_error < 0.03);
}
