//! The solver: particles, kernels, neighbour search, effects, their assembly into a scheme, and
//! the time integrator. It knows nothing of case files, terminals or pixels.

pub mod bodies;
pub mod cavities;
pub mod config;
pub mod effects;
pub mod integrator;
pub mod kernel;
pub mod memory;
pub mod neighbours;
pub mod particles;
pub mod rigid;
pub mod scheme;
pub mod shifting;
pub mod space;
pub mod timing;
pub mod walls;

pub use config::SolverConfig;
pub use integrator::{DensityExtreme, MemoryUse, RunStats, Simulation, SolverState, SolverView};
pub use kernel::KernelKind;
pub use particles::{Departures, Fluid, Walls};
pub use scheme::Isa;
pub use timing::{Phase, PhaseTimes};
