//! The probes of the seed paper's Figs. 8 and 9 on water whose answer is known: the first
//! sample of a case whose blocks leave a closed hole, an open notch and a wet line.

mod common;

/// Still water with a closed rectangular hole [0.1, 0.2] × [0.03, 0.08] in it and an open notch
/// [0.28, 0.34] × [0.08, 0.12] cut from its surface.
const BLOCKS: &str = "
[[fluid_block]]
x = [0.0, 0.4]
y = [0.0, 0.03]

[[fluid_block]]
x = [0.0, 0.1]
y = [0.03, 0.08]

[[fluid_block]]
x = [0.2, 0.4]
y = [0.03, 0.08]

[[fluid_block]]
x = [0.0, 0.28]
y = [0.08, 0.12]

[[fluid_block]]
x = [0.34, 0.4]
y = [0.08, 0.12]

[[probe]]
name = \"bubble\"
kind = \"bubble\"
region = [0.0, 0.4, 0.0, 0.2]

[[probe]]
name = \"back_hole\"
kind = \"front\"
from = \"right\"
y = 0.055

[[probe]]
name = \"back_floor\"
kind = \"front\"
from = \"right\"
y = 0.015
";

#[test]
fn enclosed_air_and_the_front_from_the_right_wall() {
    let case = common::edited("still_water", |text| {
        text.replace("[[fluid_block]]\nx = [0.0, 0.4]\ny = [0.0, 0.12]\n", BLOCKS)
    });
    let dx = case.dx();
    let out = common::run_case(&case, 1e-4);
    let first = |name: &str| out.series.column(name).unwrap()[0].1;

    // The hole, 0.1 × 0.05 m, is enclosed; the notch is open to the air and does not count.
    // The free surface (fluid fraction 0.5) lies within half a spacing of a block's edge, so
    // the area may be off by half a spacing times the hole's perimeter.
    let (area, perimeter) = (0.1 * 0.05, 2.0 * (0.1 + 0.05));
    let bubble = first("bubble");
    assert!(
        (bubble - area).abs() <= 0.5 * dx * perimeter,
        "enclosed air {bubble} m², the hole is {area} m²"
    );

    // The line through the hole is wet from the right wall to the hole's right edge, x = 0.2;
    // the line below it is wet all the way to the left wall.
    let edge = first("back_hole");
    assert!(
        (edge - 0.2).abs() < 0.5 * dx,
        "front from the right at {edge}"
    );
    assert_eq!(first("back_floor"), 0.0);
}
