//! Air particles (issue 18's `air`, two-phase SPH): water under air stays hydrostatic and the
//! phases stay apart; a diving bell's air carries the water above it.

mod common;

use common::{after, assert_conserved, edited, mean, run_case};

/// The still-water tank (0.12 m of water, roofed at 0.2 m) at dx = 1 cm, with or without air
/// particles, and a probe in the air.
fn still_water(air: bool) -> sphlab::case::Case {
    edited("still_water", |t| {
        let t = t.replace("dx = 0.005 ", "dx = 0.01 ") + AIR_PROBE;
        if air {
            t.replace("[time]", "[effects.air]\n\n[time]")
        } else {
            t
        }
    })
}

const AIR_PROBE: &str = "\n[[probe]]\nname = \"p_air\"\nkind = \"pressure\"\nat = [0.2, 0.16]\n";

#[test]
fn still_water_under_air_stays_still_and_apart() {
    let (until, from) = (0.3, 0.1);
    let plain = run_case(&still_water(false), until);
    let out = run_case(&still_water(true), until);
    assert_conserved(&out);
    let (rho, g, depth, dx) = (1000.0, 9.81, 0.12, 0.01);
    // The air adds its own weight, 2 Pa, to the floor: the water's pressure there reads as
    // without air. 2% is the probe's spread over the window in the plain run (measured: 1213
    // against 1211 Pa).
    let (p_air, p_plain) = (
        mean(&after(&out, "p_bottom", from)),
        mean(&after(&plain, "p_bottom", from)),
    );
    assert!(
        (p_air / p_plain - 1.0).abs() < 0.02,
        "floor pressure {p_air:.0} Pa under air, {p_plain:.0} Pa without"
    );
    // The air's own pressure stays near zero: the water's surface does not pump it. 5% of
    // ρ g H (59 Pa) is 0.04% of the air's density (measured: −19 Pa, the surface having
    // settled a few hundredths of a millimetre as the water compressed under its weight).
    let in_air = mean(&after(&out, "p_air", from));
    assert!(
        in_air.abs() < 0.05 * rho * g * depth,
        "the air's pressure {in_air:.1} Pa"
    );
    // No particle crosses the interface (the rows start dx/2 either side of it; measured: the
    // lowest air at 0.1248 m, the highest water at 0.1149 m).
    let air = &out.sim.air_phase().expect("the case has air").gas;
    let lowest_air = air.pos.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let highest_water = out.sim.fluid.pos.iter().map(|p| p.y).fold(0.0, f64::max);
    assert!(
        lowest_air > depth - 0.5 * dx && highest_water < depth + 0.5 * dx,
        "the phases mixed: air down to {lowest_air:.4} m, water up to {highest_water:.4} m"
    );
    // And the water stays at rest: 1% of the long-wave speed √(gH) = 1.08 m/s (measured: 1 mm/s).
    let fastest = out
        .sim
        .fluid
        .vel
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max);
    eprintln!(
        "floor {p_air:.1} / {p_plain:.1} Pa, air {in_air:.1} Pa, interface {lowest_air:.4} / \
         {highest_water:.4} m, fastest {fastest:.5} m/s"
    );
    assert!(fastest < 0.0108, "the water moves at {fastest:.4} m/s");
}

#[test]
fn a_bell_of_air_particles_carries_the_water_above_it() {
    let case = edited("diving_bell_air", |t| {
        t.replace("dx = 0.005 ", "dx = 0.01 ")
    });
    let out = run_case(&case, 0.3);
    assert_conserved(&out);
    let a0 = after(&out, "bubble", 0.0)[0];
    // The cup keeps its air: at least 95% (the cup holds 72 cells of 1 cm², one row of them
    // 17%; the air is squeezed by 1.4%; measured: all 72 at every sample).
    let least = after(&out, "bubble", 0.1)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    assert!(
        least > 0.95 * a0,
        "the cup lost its air: {least} of {a0} m²"
    );
    // The cup's air carries the water column above its interface (the cup's mouth, 0.1 m, up
    // to the surface outside): p_cup − p_top = ρ g (surface − 0.1), whatever both airs'
    // compression (measured: 0.978, the air above at −511 Pa as the water that rose into the
    // cup expanded it). 5%: the bell rocks, and the probes interpolate over a coarse lattice.
    let from = 0.1;
    let (p_cup, p_top) = (
        mean(&after(&out, "p_lid", from)),
        mean(&after(&out, "p_top", from)),
    );
    let surface = mean(&after(&out, "surface", from));
    let column = 1000.0 * 9.81 * (surface - 0.1);
    assert!(
        ((p_cup - p_top) / column - 1.0).abs() < 0.05,
        "the cup's air {p_cup:.0} Pa, the air above {p_top:.0} Pa, the water column {column:.0} Pa"
    );
}

#[test]
fn the_cost_model_counts_the_air_particles_and_their_sound_speed() {
    // A study's progress bar and a cluster job's time limit come from these estimates; with
    // air they are dominated by the air's particles and its sound speed.
    use sphlab::study::Plan;
    let case = edited("dam_break", |t| {
        t.replace("[health]", "[effects.air]\n\n[health]")
    })
    .with_dx(0.0073)
    .unwrap();
    let sim = case.build();
    let air = sim.air_phase().unwrap().gas.len();
    let built = (sim.fluid.len() + air + sim.walls.len()) as f64;
    let estimate = Plan::estimated_particles(&case);
    // The areas leave out the lattices' offsets at the walls and under the lid: 5% covers that
    // (measured 1.6%), and the air alone is 15 times the water here.
    assert!(
        (estimate / built - 1.0).abs() < 0.05,
        "estimated {estimate:.0} particles, built {built}"
    );
    assert!(air > 10 * sim.fluid.len(), "{air} air particles");
    let steps = Plan::estimated_steps(&case, 1.0);
    assert_eq!(steps, 343.0 / (case.spec.time.cfl * case.h()));
}
