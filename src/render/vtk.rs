//! Particle files for ParaView: one VTK XML PolyData file (`.vtp`, ASCII) per instant with the
//! fluid particles as vertices carrying velocity, pressure and density, and a `.pvd` collection
//! that indexes them by time, and the wall particles that stand still once in `walls.vtp` (those
//! of moving bodies per instant, indexed by `bodies.pvd`; the air particles per instant,
//! indexed by `air.pvd`). Values are written
//! with round-trip precision.

use crate::snapshot::{Scene, Seen, Snapshot};
use crate::sph::Simulation;
use crate::sph::space::Vector;
use glam::{DVec2, DVec3};
use std::fmt::Write as _;

/// The `.vtp` text of a snapshot's fluid particles (z = 0).
/// A dimension's particle files: in the plane from the snapshot (z = 0), in space from the
/// solver's own coordinates (a snapshot holds the side view).
pub trait Particles: Seen {
    /// The fluid at the snapshot's instant.
    fn fluid_vtp(snap: &Snapshot, sim: &Simulation<Self>) -> String;
    /// The walls that stand still.
    fn walls_vtp(scene: &Scene, sim: &Simulation<Self>) -> String;
}

impl Particles for DVec2 {
    fn fluid_vtp(snap: &Snapshot, _: &Simulation) -> String {
        vtp(snap)
    }
    fn walls_vtp(scene: &Scene, _: &Simulation) -> String {
        walls_vtp(scene)
    }
}

impl Particles for DVec3 {
    fn fluid_vtp(snap: &Snapshot, sim: &Simulation<DVec3>) -> String {
        let f = &sim.fluid;
        let vel: Vec<f64> = f.vel.iter().flat_map(|v| v.to_array()).collect();
        points_vtp(
            Some(snap.t),
            &f.pos,
            &[
                ("velocity", 3, &vel),
                ("pressure", 1, &snap.pressure),
                ("density", 1, &snap.density),
            ],
        )
    }
    fn walls_vtp(_: &Scene, sim: &Simulation<DVec3>) -> String {
        points_vtp(None, &sim.walls.pos, &[])
    }
}

pub fn vtp(snap: &Snapshot) -> String {
    let vel: Vec<f64> = snap.vel.iter().flat_map(|v| [v.x, v.y, 0.0]).collect();
    points_vtp(
        Some(snap.t),
        &snap.pos,
        &[
            ("velocity", 3, &vel),
            ("pressure", 1, &snap.pressure),
            ("density", 1, &snap.density),
        ],
    )
}

/// The `.vtp` text of the air particles (`air`) at time t: velocity, gauge pressure, density.
pub fn air_vtp<V: Vector>(t: f64, air: &crate::sph::effects::air::AirPhase<V>) -> String {
    let gas = &air.gas;
    let vel: Vec<f64> = gas.vel.iter().flat_map(|v| v.to_array3()).collect();
    points_vtp(
        Some(t),
        &gas.pos,
        &[
            ("velocity", 3, &vel),
            ("pressure", 1, &air.gauge_pressures()),
            ("density", 1, &gas.rho),
        ],
    )
}

/// The `.vtp` text of the wall particles that do not move in the tank's frame.
pub fn walls_vtp(scene: &Scene) -> String {
    points_vtp(None, &scene.wall_pos, &[])
}

/// The `.vtp` text of the moving bodies' wall particles at a snapshot's time.
pub fn bodies_vtp(snap: &Snapshot) -> String {
    points_vtp(Some(snap.t), &snap.moving_walls, &[])
}

/// Points as vertices with per-point arrays (name, components, values).
fn points_vtp<V: Vector>(t: Option<f64>, pos: &[V], arrays: &[(&str, usize, &[f64])]) -> String {
    let n = pos.len();
    let mut s = String::with_capacity(120 * n + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n",
    );
    writeln!(
        s,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    )
    .unwrap();
    if let Some(t) = t {
        writeln!(
            s,
            "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" \
             format=\"ascii\">{t}</DataArray>\n</FieldData>"
        )
        .unwrap();
    }
    if !arrays.is_empty() {
        s.push_str("<PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
        for &(name, components, values) in arrays {
            array(&mut s, name, components, values.iter().copied());
        }
        s.push_str("</PointData>\n");
    }
    s.push_str("<Points>\n");
    array(
        &mut s,
        "position",
        3,
        pos.iter().flat_map(|p| p.to_array3()),
    );
    s.push_str("</Points>\n<Verts>\n");
    s.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    lines(&mut s, 0..n);
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    lines(&mut s, 1..=n);
    s.push_str("</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

fn array(s: &mut String, name: &str, components: usize, values: impl Iterator<Item = f64>) {
    writeln!(
        s,
        "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{components}\" \
         format=\"ascii\">"
    )
    .unwrap();
    for (k, v) in values.enumerate() {
        let sep = if (k + 1) % components == 0 { '\n' } else { ' ' };
        write!(s, "{v}{sep}").unwrap();
    }
    s.push_str("</DataArray>\n");
}

fn lines(s: &mut String, values: impl Iterator<Item = usize>) {
    for v in values {
        writeln!(s, "{v}").unwrap();
    }
}

/// The `.pvd` collection: (time, file name relative to the .pvd) for every instant.
pub fn pvd(entries: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, file) in entries {
        writeln!(
            s,
            "<DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\"/>"
        )
        .unwrap();
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}
