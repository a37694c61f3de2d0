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

/// A wall transducer reads what the water presses on its face. At t = 0 the water is set up
/// hydrostatic, so the transducers must read ρ0 g (H − y) on the side walls and ρ0 g H on the
/// floor: 0.5% of the bottom pressure covers the kernel interpolation over a face of 2 spacings.
/// Later the water's own pressure breathes by a few per cent (the still-water test's 2%
/// bound); a transducer must follow it, so it is compared with the pressure interpolated in the
/// middle of the tank at the same height, within 1% of the bottom pressure at every sample. A
/// transducer above the water reads the air's gauge pressure, zero.
#[test]
fn transducers_read_hydrostatic_pressure() {
    let probe = |name: &str, at: [f64; 2], diameter: &str| {
        format!(
            "\n[[probe]]\nname = \"{name}\"\nkind = \"pressure\"\nat = [{}, {}]\n{diameter}\n",
            at[0], at[1]
        )
    };
    let face = "diameter = 0.009";
    let heights = [0.02, 0.05, 0.08];
    let case = common::edited("still_water", |mut text| {
        for (k, y) in heights.iter().enumerate() {
            text += &probe(&format!("left{k}"), [0.0, *y], face);
            text += &probe(&format!("right{k}"), [0.4, *y], face);
            text += &probe(&format!("inside{k}"), [0.2, *y], "");
        }
        text += &probe("floor", [0.2, 0.0], face);
        text += &probe("dry", [0.4, 0.16], face);
        text
    });
    let out = common::run_case(&case, 0.3);
    let (rho0, g, depth) = (1000.0, 9.81, 0.12);
    let bottom = rho0 * g * depth;
    let column = |name: &str| out.series.column(name).unwrap();
    for (k, y) in heights.iter().enumerate() {
        let hydrostatic = rho0 * g * (depth - y);
        let inside = column(&format!("inside{k}"));
        for side in ["left", "right"] {
            let wall = column(&format!("{side}{k}"));
            let (t0, p0) = wall[0];
            assert_eq!(t0, 0.0);
            assert!(
                (p0 - hydrostatic).abs() < 0.005 * bottom,
                "{side} wall at y = {y}, t = 0: {p0:.1} Pa, hydrostatic {hydrostatic:.1} Pa"
            );
            for (&(t, p), &(_, q)) in wall.iter().zip(&inside) {
                assert!(
                    (p - q).abs() < 0.01 * bottom,
                    "{side} wall at y = {y}, t = {t}: {p:.1} Pa, inside {q:.1} Pa"
                );
            }
        }
    }
    let (_, floor) = column("floor")[0];
    assert!(
        (floor - bottom).abs() < 0.005 * bottom,
        "floor at t = 0: {floor:.1} Pa, hydrostatic {bottom:.1} Pa"
    );
    assert!(column("dry").iter().all(|&(_, p)| p == 0.0));
}
