//! `cargo bench`: the solver's two neighbour loops (the force pass, in its two parts, and the
//! density rate), a neighbour-list rebuild and a whole time step, on the dam break at dx = L/100
//! (20,000 fluid particles), on rayon's default thread pool (all cores).
//!
//! The loops run on the state after a few steps, copied out of the simulation: they rewrite
//! pressures and rates from positions, velocities and densities, so repeating them is the same
//! work every time.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec2;
use sphlab::case::Case;
use sphlab::sph::scheme::{DensitySums, Isa, assemble};
use std::hint::black_box;
use std::path::Path;

fn dam_break_20k() -> sphlab::sph::Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let case = Case::load(&path)
        .and_then(|c| c.with_dx(0.00146))
        .expect("the shipped dam break is valid");
    let mut sim = case.build();
    for _ in 0..20 {
        sim.step();
    }
    sim
}

fn kernels(c: &mut Criterion) {
    let mut sim = dam_break_20k();
    let config = sim.config().clone();
    let scheme = assemble(&config, Isa::from_env());
    let body = sim.body().at(sim.t);
    let nb = sim.neighbourhood().clone();
    let mut fluid = sim.fluid.clone();
    let mut walls = sim.walls.clone();
    let mut acc = vec![DVec2::ZERO; fluid.len()];
    let mut drho = vec![0.0; fluid.len()];
    let mut work = vec![DensitySums::default(); fluid.len()];
    let n = fluid.len();

    let mut g = c.benchmark_group(format!("dam_break_{n}"));
    g.sample_size(30);
    g.bench_function("pressures (EOS + wall extrapolation)", |b| {
        b.iter(|| scheme.pressures(body, &nb, &mut fluid, &mut walls))
    });
    g.bench_function("accelerations", |b| {
        b.iter(|| scheme.accelerations(body, &nb, &fluid, &walls, &mut acc))
    });
    g.bench_function("forces (both)", |b| {
        b.iter(|| {
            scheme.pressures(body, &nb, &mut fluid, &mut walls);
            scheme.accelerations(body, &nb, &fluid, &walls, &mut acc)
        })
    });
    g.bench_function("density_rate", |b| {
        b.iter(|| scheme.density_rate(body, &nb, &fluid, &walls, &mut work, &mut drho))
    });
    let mut rebuilt = dam_break_20k();
    g.bench_function("neighbour rebuild (sort, permutation, lists)", |b| {
        b.iter(|| rebuilt.rebuild_neighbours())
    });
    g.bench_function("whole step", |b| b.iter(|| sim.step()));
    g.finish();
    black_box((acc, drho));
}

criterion_group!(benches, kernels);
criterion_main!(benches);
