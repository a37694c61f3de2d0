//! Particle files for ParaView: one VTK XML PolyData file (`.vtp`, ASCII) per instant with the
//! fluid particles as vertices carrying velocity, pressure and density, and a `.pvd` collection
//! that indexes them by time. Values are written with round-trip precision.

use crate::snapshot::Snapshot;
use std::fmt::Write as _;

/// The `.vtp` text of a snapshot's fluid particles (z = 0).
pub fn vtp(snap: &Snapshot) -> String {
    let n = snap.pos.len();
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
    writeln!(
        s,
        "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" \
         format=\"ascii\">{}</DataArray>\n</FieldData>",
        snap.t
    )
    .unwrap();
    s.push_str("<PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    array(
        &mut s,
        "velocity",
        3,
        snap.vel.iter().flat_map(|v| [v.x, v.y, 0.0]),
    );
    array(&mut s, "pressure", 1, snap.pressure.iter().copied());
    array(&mut s, "density", 1, snap.density.iter().copied());
    s.push_str("</PointData>\n<Points>\n");
    array(
        &mut s,
        "position",
        3,
        snap.pos.iter().flat_map(|p| [p.x, p.y, 0.0]),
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
