//! Water may leave an open tank: spray over the top of a wall is physics, not a numerical
//! failure. It is dropped from the solver and counted (run.json's left_tank), the energy check
//! counts what it carried away, and a run resumed after water left continues bit for bit.

mod common;

use sphlab::case::Case;
use sphlab::run::Session;

/// A wide dam break (0.3 × 0.24 m) in a tank whose walls stand 0.25 m: the jet up the right wall
/// goes over it (6 particles at L/20, from t ≈ 0.56 s). L/20, to be quick.
fn low_walls() -> Case {
    common::edited("dam_break", |t| {
        t.replace("height = 1.2 ", "height = 0.25 ")
            .replace("x = [0.0, 0.146]", "x = [0.0, 0.3]")
            .replace("y = [0.0, 0.292]", "y = [0.0, 0.24]")
    })
    .with_dx(0.0073)
    .unwrap()
}

#[test]
fn water_over_a_low_wall_leaves_the_simulation_and_is_counted() {
    let case = low_walls();
    let start = case.build().fluid.len() as u64;
    let out = Session::start(case).run_to_end(0.8, &mut ());
    let s = &out.summary;
    assert_eq!(s.failure, None);
    let left = &s.left_tank;
    assert!(left.particles > 0, "no water went over the 0.35 m wall");
    // The jet climbs the right wall: water leaves over it.
    assert!(left.over_right_wall > 0, "{left:?}");
    assert_eq!(left.over_left_wall + left.over_right_wall, left.particles);
    assert_eq!(s.fluid_particles as u64 + left.particles, start);
    // Mass: what stayed plus what left is what there was (to rounding: m·n summed two ways).
    assert!((s.mass_end + left.mass - s.mass_start).abs() <= 1e-12 * s.mass_start);
    let (first, last) = (left.first_t.unwrap(), left.last_t.unwrap());
    assert!(
        0.3 < first && first <= last && last <= 0.8,
        "{first} {last}"
    );
    // What is left in the solver is in the tank.
    assert_eq!(s.particles_outside, 0);
    assert!(s.max_energy_growth <= 0.01, "{}", s.max_energy_growth);
}

#[test]
fn a_run_resumed_after_water_left_continues_bit_for_bit() {
    let whole = Session::start(low_walls()).run_to_end(0.7, &mut ());
    let mut first = Session::start(low_walls());
    first.run_to(0.6, &mut ());
    let checkpoint = sphlab::checkpoint::Checkpoint::from_bytes(&first.checkpoint().to_bytes())
        .expect("the checkpoint reads back");
    assert!(
        checkpoint.solver.left.particles > 0,
        "nothing had left by 0.6 s"
    );
    let resumed = Session::resume(low_walls(), checkpoint)
        .unwrap()
        .run_to_end(0.7, &mut ());
    assert_eq!(resumed.series.times, whole.series.times);
    assert_eq!(common::bits(&resumed.series), common::bits(&whole.series));
    assert_eq!(resumed.summary.left_tank, whole.summary.left_tank);
}
