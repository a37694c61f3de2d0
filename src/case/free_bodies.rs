//! A case's `[[body]]` tables as free rigid bodies: their shapes, their mass properties
//! (computed from the shape unless given), their freedoms and springs, checked field by field.

use super::bodies::{Shape, Solid};
use super::schema::{BodyShape, BodySpec, CaseFile, Dof, RectSpec, TankSpec};
use crate::sph::effects::Invalid;
use crate::sph::rigid::{Dofs, RigidBody, Spring};
use glam::DVec2;

/// Area, centroid and polar moment of area about the centroid [m⁴] of a shape of uniform
/// density.
pub struct AreaProperties {
    pub area: f64,
    pub centroid: DVec2,
    pub polar: f64,
}

/// A rectangle's is w h, its centre, w h (w² + h²)/12; a circle's π R², its centre, π R⁴/2; a
/// polygon's from its corners (the shoelace formulas: Green's theorem over each edge).
pub fn area_properties(shape: &Shape) -> AreaProperties {
    match shape {
        Shape::Rect(r) => {
            let (w, h) = (r.x[1] - r.x[0], r.y[1] - r.y[0]);
            AreaProperties {
                area: w * h,
                centroid: DVec2::new(0.5 * (r.x[0] + r.x[1]), 0.5 * (r.y[0] + r.y[1])),
                polar: w * h * (w * w + h * h) / 12.0,
            }
        }
        Shape::Circle { centre, radius } => {
            let area = std::f64::consts::PI * radius * radius;
            AreaProperties {
                area,
                centroid: *centre,
                polar: 0.5 * area * radius * radius,
            }
        }
        Shape::Polygon(v) => {
            // About the first corner, for round-off; then moved to the centroid.
            let o = v[0];
            let (mut a2, mut c6, mut j12) = (0.0, DVec2::ZERO, 0.0);
            for k in 0..v.len() {
                let (p, q) = (v[k] - o, v[(k + 1) % v.len()] - o);
                let cross = p.perp_dot(q);
                a2 += cross;
                c6 += cross * (p + q);
                j12 += cross * (p.dot(p) + p.dot(q) + q.dot(q));
            }
            let area = 0.5 * a2;
            let c = c6 / (3.0 * a2);
            AreaProperties {
                area,
                centroid: o + c,
                polar: j12 / 12.0 - area * c.length_squared(),
            }
        }
        Shape::Plate(p) => {
            let length = (p.to - p.from).length();
            AreaProperties {
                area: length * p.thickness,
                centroid: 0.5 * (p.from + p.to),
                polar: length * p.thickness * (length * length + p.thickness * p.thickness) / 12.0,
            }
        }
    }
}

/// Checks the case's bodies: the field at fault and why.
pub fn validate(s: &CaseFile) -> Result<(), Invalid> {
    for (k, b) in s.bodies.iter().enumerate() {
        if b.name.trim().is_empty() || s.bodies[..k].iter().any(|o| o.name == b.name) {
            return Err((
                format!("body[{k}].name"),
                format!("{:?} must be a name no other body has", b.name),
            ));
        }
    }
    let bodies = free_solids(&s.bodies, &s.tank, s.resolution.dx)?;
    check_placement(s, &bodies)?;
    if !s.bodies.is_empty() && s.effects.entrapped_air.is_some() {
        return Err((
            "effects.entrapped_air".into(),
            "trapped air is not yet coupled to free bodies: this case has one".into(),
        ));
    }
    Ok(())
}

/// Checks where the bodies stand at t = 0: each thick enough for the wall model (as an
/// obstacle must be), clear of the fixed solids (obstacles, plates, the bed) and of each other,
/// and each spring anchored in the water's space, not inside a solid.
fn check_placement(s: &CaseFile, bodies: &[Solid]) -> Result<(), Invalid> {
    let r = &s.resolution;
    let dx = r.dx;
    // As for obstacles (case/mod.rs): water on two sides of a solid must not see each other
    // through it, and two layers of wall particles keep the wall model whole.
    let min_thickness = (2.0 * dx).max(2.0 * r.h_over_dx * dx - dx);
    let fixed: Vec<Shape> = s
        .obstacles
        .iter()
        .map(|o| Shape::Rect(o.rect()))
        .chain(
            s.plates
                .iter()
                .map(|p| Shape::Plate(super::bodies::plate(p))),
        )
        .chain(super::bodies::bed(&s.tank).map(|b| b.shape))
        .collect();
    let names = |k: usize| -> String {
        match k {
            k if k < s.obstacles.len() => format!("obstacle[{k}]"),
            k if k < s.obstacles.len() + s.plates.len() => {
                format!("plate[{}]", k - s.obstacles.len())
            }
            _ => "tank.bed".into(),
        }
    };
    for (k, body) in bodies.iter().enumerate() {
        let at = format!("body[{k}]");
        let thin = match &body.shape {
            Shape::Rect(q) => Some((q.x[1] - q.x[0]).min(q.y[1] - q.y[0])),
            Shape::Circle { radius, .. } => Some(2.0 * radius),
            _ => None,
        };
        if let Some(thin) = thin.filter(|&t| t < min_thickness * (1.0 - 1e-9)) {
            return Err((
                at,
                format!(
                    "is {thin:.4} m across, narrower than the {min_thickness:.4} m the wall model \
                     needs at dx = {dx} m: water would see through it; use a finer dx, a larger \
                     body, or shape = \"plate\" (which holds at any thickness)"
                ),
            ));
        }
        // Points of the body, dx/2 apart (its corners too), inside another solid.
        let (lo, hi) = body.shape.bounds();
        let step = 0.5 * dx;
        let (nx, ny) = (
            ((hi.x - lo.x) / step).ceil() as usize,
            ((hi.y - lo.y) / step).ceil() as usize,
        );
        let samples: Vec<DVec2> = (0..=ny)
            .flat_map(|j| (0..=nx).map(move |i| lo + step * DVec2::new(i as f64, j as f64)))
            .chain(body.shape.outline())
            .filter(|&p| body.shape.depth(p) >= 0.0)
            .collect();
        let inside = |other: &Shape| samples.iter().any(|&p| other.depth(p) > 1e-9 * dx);
        if let Some(f) = fixed.iter().position(&inside) {
            return Err((
                at,
                format!(
                    "starts overlapping {}: a body must start clear of the walls",
                    names(f)
                ),
            ));
        }
        if let Some(j) = (0..k).find(|&j| inside(&bodies[j].shape)) {
            return Err((
                at,
                format!("starts overlapping body[{j}]: bodies must start apart"),
            ));
        }
        let free = body.free.as_ref().expect("a body is free");
        for (n, spring) in free.springs.iter().enumerate() {
            let a = spring.anchor;
            let solid = fixed
                .iter()
                .map(|f| f.depth(a))
                .chain(bodies.iter().map(|b| b.shape.depth(a)))
                .any(|d| d > 0.0);
            let outside = a.x < 0.0 || a.x > s.tank.width || a.y < 0.0;
            if solid || outside {
                return Err((
                    format!("{at}.spring[{n}].anchor"),
                    format!(
                        "[{}, {}] lies inside a solid or outside the tank: anchor it where the \
                         water is (a mooring on the floor sits on its face, y = 0)",
                        a.x, a.y
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Turns the obstacles and plates declared `motion = "free"` into bodies (before the case's
/// own [[body]] entries, in the file's order), each with its `body` table's name, mass and
/// freedoms, so that one body model serves them all; probes that number obstacles and plates
/// are renumbered to the solids left. Returns the field at fault and why.
pub fn gather_free(s: &mut CaseFile) -> Result<(), Invalid> {
    let is_free = |m: &Option<super::schema::MotionSpec>| {
        m.as_ref()
            .is_some_and(|m| m.law == super::schema::LawKind::Free)
    };
    let take = |kind: &str,
                k: usize,
                free: bool,
                body: Option<BodySpec>|
     -> Result<Option<BodySpec>, Invalid> {
        let at = format!("{kind}[{k}].body");
        match (free, body) {
            (false, None) => Ok(None),
            (false, Some(_)) => Err((
                at,
                format!("only a free {kind} (motion = \"free\") has a body table"),
            )),
            (true, None) => Err((
                at,
                format!(
                    "a free {kind} needs a [{kind}.body] table with its name and its density \
                     or mass"
                ),
            )),
            (true, Some(b)) => {
                let own = [
                    ("shape", b.shape.is_some()),
                    ("x", b.x.is_some()),
                    ("y", b.y.is_some()),
                    ("centre", b.centre.is_some()),
                    ("radius", b.radius.is_some()),
                    ("vertices", b.vertices.is_some()),
                    ("from", b.from.is_some()),
                    ("to", b.to.is_some()),
                    ("thickness", b.thickness.is_some()),
                ];
                if let Some((name, _)) = own.iter().find(|f| f.1) {
                    return Err((
                        format!("{at}.{name}"),
                        format!("a free {kind}'s body has the {kind}'s shape: leave out {name}"),
                    ));
                }
                Ok(Some(b))
            }
        }
    };
    let mut gathered = Vec::new();
    let mut obstacle_index = Vec::new();
    let mut kept = Vec::new();
    for (k, mut o) in std::mem::take(&mut s.obstacles).into_iter().enumerate() {
        match take("obstacle", k, is_free(&o.motion), o.body.take())? {
            Some(b) => {
                let b = BodySpec {
                    shape: Some(BodyShape::Rectangle),
                    x: Some(o.x),
                    y: Some(o.y),
                    ..b
                };
                free_solid(&b, &format!("obstacle[{k}].body"), &s.tank, s.resolution.dx)?;
                gathered.push(b);
                obstacle_index.push(None);
            }
            None => {
                obstacle_index.push(Some(kept.len()));
                kept.push(o);
            }
        }
    }
    s.obstacles = kept;
    let mut plate_index = Vec::new();
    let mut kept = Vec::new();
    for (k, mut p) in std::mem::take(&mut s.plates).into_iter().enumerate() {
        match take("plate", k, is_free(&p.motion), p.body.take())? {
            Some(b) => {
                let b = BodySpec {
                    shape: Some(BodyShape::Plate),
                    from: Some(p.from),
                    to: Some(p.to),
                    thickness: Some(p.thickness),
                    ..b
                };
                free_solid(&b, &format!("plate[{k}].body"), &s.tank, s.resolution.dx)?;
                gathered.push(b);
                plate_index.push(None);
            }
            None => {
                plate_index.push(Some(kept.len()));
                kept.push(p);
            }
        }
    }
    s.plates = kept;
    for (i, probe) in s.probes.iter_mut().enumerate() {
        for (kind, target, index) in [
            ("obstacle", &mut probe.obstacle, &obstacle_index),
            ("plate", &mut probe.plate, &plate_index),
        ] {
            let Some(k) = *target else { continue };
            match index.get(k) {
                Some(Some(new)) => *target = Some(*new),
                Some(None) => {
                    return Err((
                        format!("probe[{i}].{kind}"),
                        format!("{kind} {k} moves freely: name its body instead (body = \"...\")"),
                    ));
                }
                // Out of range: the probes' own check says so.
                None => {}
            }
        }
    }
    s.bodies.splice(0..0, gathered);
    Ok(())
}

/// The bodies of a case as solids with their rigid-body data, or the field at fault and why.
pub fn free_solids(bodies: &[BodySpec], tank: &TankSpec, dx: f64) -> Result<Vec<Solid>, Invalid> {
    bodies
        .iter()
        .enumerate()
        .map(|(k, b)| free_solid(b, &format!("body[{k}]"), tank, dx))
        .collect()
}

fn free_solid(b: &BodySpec, at: &str, tank: &TankSpec, dx: f64) -> Result<Solid, Invalid> {
    let field = |name: &str| format!("{at}.{name}");
    let bad = |name: &str, message: String| Err((field(name), message));
    let point = |name: &str, p: [f64; 2]| -> Result<DVec2, Invalid> {
        let p = DVec2::from(p);
        if p.is_finite() {
            Ok(p)
        } else {
            Err((field(name), format!("must be a point [x, y], got {p}")))
        }
    };
    // Every field the shape does not use is refused, so that a misplaced one is not ignored.
    let given = [
        ("x", b.x.is_some()),
        ("y", b.y.is_some()),
        ("centre", b.centre.is_some()),
        ("radius", b.radius.is_some()),
        ("vertices", b.vertices.is_some()),
        ("from", b.from.is_some()),
        ("to", b.to.is_some()),
        ("thickness", b.thickness.is_some()),
    ];
    let Some(body_shape) = b.shape else {
        return bad(
            "shape",
            "a body needs a shape: \"rectangle\", \"circle\", \"polygon\" or \"plate\"".into(),
        );
    };
    let (used, kind): (&[&str], &str) = match body_shape {
        BodyShape::Rectangle => (&["x", "y"], "rectangle"),
        BodyShape::Circle => (&["centre", "radius"], "circle"),
        BodyShape::Polygon => (&["vertices"], "polygon"),
        BodyShape::Plate => (&["from", "to", "thickness"], "plate"),
    };
    for (name, present) in given {
        if present && !used.contains(&name) {
            return bad(
                name,
                format!("a {kind} does not take {name} (it takes {used:?})"),
            );
        }
        if !present && used.contains(&name) {
            return bad(name, format!("a {kind} needs {name}"));
        }
    }
    let shape = match body_shape {
        BodyShape::Rectangle => {
            let (x, y) = (b.x.expect("checked"), b.y.expect("checked"));
            for (name, r) in [("x", x), ("y", y)] {
                if !(r[0].is_finite() && r[1].is_finite() && r[1] - r[0] >= 2.0 * dx) {
                    return bad(
                        name,
                        format!(
                            "must be [min, max] at least 2 dx = {} m apart, got {r:?}",
                            2.0 * dx
                        ),
                    );
                }
            }
            Shape::Rect(RectSpec { x, y, z: None })
        }
        BodyShape::Circle => {
            let centre = point("centre", b.centre.expect("checked"))?;
            let radius = b.radius.expect("checked");
            if !(radius.is_finite() && radius >= dx) {
                return bad(
                    "radius",
                    format!("must be at least one spacing dx = {dx} m, got {radius}"),
                );
            }
            Shape::Circle { centre, radius }
        }
        BodyShape::Polygon => {
            let v = b.vertices.as_ref().expect("checked");
            if v.len() < 3 {
                return bad(
                    "vertices",
                    format!("needs 3 corners or more, got {}", v.len()),
                );
            }
            let mut corners = v
                .iter()
                .map(|&p| point("vertices", p))
                .collect::<Result<Vec<_>, _>>()?;
            let area = area_properties(&Shape::Polygon(corners.clone())).area;
            if area < 0.0 {
                corners.reverse();
            }
            if area.abs() < 4.0 * dx * dx {
                return bad(
                    "vertices",
                    format!(
                        "enclose {:.3e} m², less than 4 dx² = {:.3e} m²",
                        area.abs(),
                        4.0 * dx * dx
                    ),
                );
            }
            Shape::Polygon(corners)
        }
        BodyShape::Plate => {
            let (from, to) = (
                point("from", b.from.expect("checked"))?,
                point("to", b.to.expect("checked"))?,
            );
            let thickness = b.thickness.expect("checked");
            if (to - from).length() < dx {
                return bad(
                    "to",
                    format!("the plate must be at least one spacing dx = {dx} m long"),
                );
            }
            if !(thickness.is_finite() && thickness > 0.0) {
                return bad("thickness", format!("must be above zero, got {thickness}"));
            }
            Shape::Plate(crate::sph::bodies::Plate {
                from,
                to,
                thickness,
            })
        }
    };
    for c in shape.outline() {
        if !(c.x > 0.0 && c.x < tank.width && c.y > 0.0 && (!tank.roof || c.y < tank.height)) {
            return bad(
                used[0],
                format!(
                    "reaches ({:.4}, {:.4}) m, outside the tank [0, {}] × [0, {}]",
                    c.x, c.y, tank.width, tank.height
                ),
            );
        }
    }
    let props = area_properties(&shape);
    let mass = match (b.density, b.mass) {
        (Some(rho), None) if rho.is_finite() && rho > 0.0 => rho * props.area,
        (None, Some(m)) if m.is_finite() && m > 0.0 => m,
        (Some(_), Some(_)) => {
            return bad("mass", "give density or mass, not both".into());
        }
        (None, None) => {
            return bad(
                "density",
                "a body needs a density [kg/m³] or a mass [kg per metre of depth]".into(),
            );
        }
        (Some(v), None) => return bad("density", format!("must be above zero, got {v}")),
        (None, Some(v)) => return bad("mass", format!("must be above zero, got {v}")),
    };
    let centre = match b.centre_of_mass {
        Some(c) => {
            let c = point("centre_of_mass", c)?;
            if shape.depth(c) < 0.0 {
                return bad(
                    "centre_of_mass",
                    format!("{c} lies outside the body's shape"),
                );
            }
            c
        }
        None => props.centroid,
    };
    // Uniform density unless given; the parallel-axis theorem for a centre of mass moved.
    let inertia = match b.inertia {
        Some(i) if i.is_finite() && i > 0.0 => i,
        Some(i) => return bad("inertia", format!("must be above zero, got {i}")),
        None => mass * (props.polar / props.area + (centre - props.centroid).length_squared()),
    };
    let mut dofs = Dofs::ALL;
    if let Some(k) = (1..b.fixed.len()).find(|&k| b.fixed[..k].contains(&b.fixed[k])) {
        return bad(
            "fixed",
            format!("{:?} is given twice", b.fixed[k]).to_lowercase(),
        );
    }
    for d in &b.fixed {
        match d {
            Dof::Surge => dofs.surge = false,
            Dof::Heave => dofs.heave = false,
            Dof::Roll => dofs.roll = false,
        }
    }
    let hinge = b.hinge.map(|h| point("hinge", h)).transpose()?;
    if hinge.is_some() && !b.fixed.is_empty() {
        return bad(
            "fixed",
            "a hinged body turns about its hinge and nothing else: leave out fixed".into(),
        );
    }
    let vel = b.velocity.map(|v| point("velocity", v)).transpose()?;
    let omega = match b.angular_velocity {
        Some(w) if w.is_finite() => w.to_radians(),
        Some(w) => return bad("angular_velocity", format!("must be finite, got {w}")),
        None => 0.0,
    };
    let mut body = RigidBody::new(mass, inertia, centre, dofs, vel.unwrap_or_default(), omega);
    body.hinge = hinge;
    if let Some(h) = hinge {
        // About a hinge the centre moves with the angle alone.
        body.state.vel = omega * (centre - h).perp();
        if vel.is_some() {
            return bad(
                "velocity",
                "a hinged body's velocity follows from its angular_velocity".into(),
            );
        }
    }
    if let Some(f) = b.friction {
        if !(f.is_finite() && f >= 0.0) {
            return bad("friction", format!("must be ≥ 0, got {f}"));
        }
        body.friction = f;
    }
    if let Some(t) = b.release {
        if !(t.is_finite() && t >= 0.0) {
            return bad("release", format!("must be a time ≥ 0 s, got {t}"));
        }
        body.release = t;
    }
    for (s, spec) in b.springs.iter().enumerate() {
        let at = |name: &str| format!("{at}.spring[{s}].{name}");
        let anchor = point("spring.anchor", spec.anchor).map_err(|(_, m)| (at("anchor"), m))?;
        let attach = point("spring.attach", spec.attach).map_err(|(_, m)| (at("attach"), m))?;
        if !(spec.stiffness.is_finite() && spec.stiffness >= 0.0) {
            return Err((
                at("stiffness"),
                format!("must be ≥ 0 N/m, got {}", spec.stiffness),
            ));
        }
        let rest_length = spec.rest_length.unwrap_or((attach - anchor).length());
        let damping = spec.damping.unwrap_or(0.0);
        if !(rest_length.is_finite() && rest_length >= 0.0) {
            return Err((
                at("rest_length"),
                format!("must be ≥ 0 m, got {rest_length}"),
            ));
        }
        if !(damping.is_finite() && damping >= 0.0) {
            return Err((at("damping"), format!("must be ≥ 0 N s/m, got {damping}")));
        }
        body.springs.push(Spring {
            anchor,
            attach,
            stiffness: spec.stiffness,
            rest_length,
            damping,
        });
    }
    Ok(Solid {
        shape,
        motion: None,
        free: Some(body),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_polygon_has_the_properties_of_the_rectangle_it_draws() {
        let r = RectSpec {
            x: [1.0, 3.0],
            y: [0.5, 1.5],
            z: None,
        };
        let a = area_properties(&Shape::Rect(r));
        let p = area_properties(&Shape::Polygon(Shape::Rect(r).outline()));
        assert!((a.area - p.area).abs() < 1e-12);
        assert!((a.centroid - p.centroid).length() < 1e-12);
        assert!(
            (a.polar - p.polar).abs() < 1e-12,
            "{} vs {}",
            a.polar,
            p.polar
        );
    }

    #[test]
    fn a_triangle_has_its_textbook_centroid_and_inertia() {
        // Right triangle with legs b = 3, h = 2: centroid (1, 2/3), J_c = b h (b² + h²)/36.
        let t = Shape::Polygon(vec![
            DVec2::ZERO,
            DVec2::new(3.0, 0.0),
            DVec2::new(0.0, 2.0),
        ]);
        let p = area_properties(&t);
        assert!((p.area - 3.0).abs() < 1e-12);
        assert!((p.centroid - DVec2::new(1.0, 2.0 / 3.0)).length() < 1e-12);
        assert!((p.polar - 6.0 * 13.0 / 36.0).abs() < 1e-12, "{}", p.polar);
        assert!(t.depth(DVec2::new(0.5, 0.5)) > 0.0 && t.depth(DVec2::new(2.0, 2.0)) < 0.0);
    }
}
