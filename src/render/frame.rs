//! One picture of the fluid: particles as discs of diameter dx coloured by a field (or only the
//! free surface's outline, as the seed paper's figures print it), the tank walls and obstacles
//! as solid grey shapes, axes in metres, a colour bar, and a label with the time, the case and
//! dx. [`sequence`] stacks several instants like the seed paper's Fig. 9; [`grid`] sets several
//! runs side by side at several instants, and [`outlines`] draws their free surfaces over each
//! other.

use super::chart::{format_tick, nice_ticks};
use super::colormap::viridis;
use super::font::{Anchor, TextStyle, draw_text, text_width};
use super::{ColorRange, Field};
use crate::case::bodies::Shape;
use crate::snapshot::{Scene, Snapshot};
use std::str::FromStr;
use tiny_skia::{
    Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, PixmapPaint, Rect, Stroke, Transform,
};

pub const BACKGROUND: [u8; 3] = [255, 255, 255];
pub const WALL: [u8; 3] = [96, 96, 96];
pub const INK: [u8; 3] = [0, 0, 0];
/// Air the water has trapped: a pale blue, lighter than any viridis colour the particles take.
const TRAPPED_AIR: [u8; 3] = [200, 225, 255];
/// Air particles: a pale grey-blue, lighter than any colour of the water's scale.
const AIR_PARTICLES: [u8; 3] = [190, 205, 225];

const MARGIN: f32 = 12.0;
/// Height of the band above each scene that holds its label.
pub const HEADER: f32 = 34.0;
/// Width of the colour-bar panel at the right.
const COLORBAR_PANEL: f32 = 150.0;
const BAR_WIDTH: f32 = 18.0;
/// Room left of a scene for the y axis' tick labels, and below it for the x axis'.
pub const AXIS_LEFT: f32 = 62.0;
pub const AXIS_BOTTOM: f32 = 28.0;

/// What a frame shows of the fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Every particle, coloured by the style's field.
    Particles,
    /// Only the free surface (the fluid fraction's 0.5 iso-line, as the probes define it), in
    /// black: the seed paper's figures, for print in black and white.
    Outline,
}

impl FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "particles" => Ok(View::Particles),
            "outline" => Ok(View::Outline),
            _ => Err(format!(
                "unknown view {s:?}: choose particles (coloured discs) or outline (the free \
                 surface only)"
            )),
        }
    }
}

/// How to draw frames.
#[derive(Clone, Copy, Debug)]
pub struct FrameStyle {
    pub field: Field,
    pub range: ColorRange,
    /// Width of the whole image in pixels (of one column, for [`grid`]).
    pub width: u32,
    /// The part of the tank drawn, [x0, x1, y0, y1] in metres; None: the whole tank.
    pub crop: Option<[f64; 4]>,
    pub view: View,
    /// Draw the air particles (`air`), faintly, under the water.
    pub show_air: bool,
}

impl FrameStyle {
    /// Particles coloured by `field` over `range`, the whole tank.
    pub fn new(field: Field, range: ColorRange, width: u32) -> Self {
        Self {
            field,
            range,
            width,
            crop: None,
            view: View::Particles,
            show_air: false,
        }
    }

    /// Width of the colour bar's panel: for outlines, which have no colours, only room for the
    /// last x tick's label.
    fn colorbar_panel(&self) -> f32 {
        match self.view {
            View::Particles => COLORBAR_PANEL,
            View::Outline => 3.0 * MARGIN,
        }
    }

    /// The world box drawn for `scene`.
    pub fn world(&self, scene: &Scene) -> [f64; 4] {
        self.crop.unwrap_or_else(|| world_box(scene))
    }
}

/// Parses `--crop X0,X1,Y0,Y1` (metres) and checks it against the tank's box [x0, x1, y0, y1]:
/// four numbers, increasing, overlapping the tank.
pub fn parse_crop(arg: &str, tank: [f64; 4]) -> Result<[f64; 4], String> {
    let values: Vec<f64> = arg
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            format!("--crop takes X0,X1,Y0,Y1 in metres like 0.4,0.6,0,0.2, not {arg:?}")
        })?;
    let [x0, x1, y0, y1] = values[..] else {
        return Err(format!(
            "--crop takes four numbers X0,X1,Y0,Y1 in metres, got {} in {arg:?}",
            values.len()
        ));
    };
    if !values.iter().all(|v| v.is_finite()) || x1 <= x0 || y1 <= y0 {
        return Err(format!(
            "--crop {arg}: needs X0 < X1 and Y0 < Y1, finite, in metres"
        ));
    }
    let [tx0, tx1, ty0, ty1] = tank;
    if x1 <= tx0 || x0 >= tx1 || y1 <= ty0 || y0 >= ty1 {
        return Err(format!(
            "--crop {arg} lies outside the tank, which spans x in [{tx0}, {tx1}] and y in \
             [{ty0}, {ty1}] m"
        ));
    }
    Ok([x0, x1, y0, y1])
}

/// Narrowest image that leaves room for the scene and the colour bar.
pub const MIN_WIDTH: u32 = 320;
/// Widest image accepted (wider PNGs are unwieldy and slow to encode).
pub const MAX_WIDTH: u32 = 8192;

/// Where a scene (the tank and its walls) lands in the image: pixel = origin + scale·(world −
/// world_min), y pointing down.
#[derive(Clone, Copy, Debug)]
pub struct SceneLayout {
    /// Top-left pixel of the scene.
    pub left: f32,
    pub top: f32,
    /// Pixels per metre.
    pub scale: f32,
    /// World x at the scene's left edge and world y at its top edge [m].
    pub x_min: f64,
    pub y_max: f64,
    pub width: f32,
    pub height: f32,
}

impl SceneLayout {
    /// The world box [x0, x1, y0, y1] drawn `width` pixels wide, its top left corner at
    /// (`left`, `top`) rounded to whole pixels.
    pub fn fit([x_min, x_max, y_min, y_max]: [f64; 4], left: f32, top: f32, width: f32) -> Self {
        let width = width.round().max(1.0);
        let scale = width / (x_max - x_min) as f32;
        Self {
            left: left.round(),
            top: top.round(),
            scale,
            x_min,
            y_max,
            width,
            height: ((y_max - y_min) as f32 * scale).ceil().max(1.0),
        }
    }

    /// The layout of a frame's scene in an image `style.width` pixels wide, its top at `top`.
    fn of_frame(scene: &Scene, style: &FrameStyle, top: f32) -> Self {
        let left = MARGIN + AXIS_LEFT;
        let width = style.width as f32 - left - style.colorbar_panel();
        Self::fit(style.world(scene), left, top, width)
    }

    /// The world box back: [x0, x1, y0, y1].
    fn world(&self) -> [f64; 4] {
        let (w, h) = (
            (self.width / self.scale) as f64,
            (self.height / self.scale) as f64,
        );
        [self.x_min, self.x_min + w, self.y_max - h, self.y_max]
    }

    /// The same layout with its corner at the origin, to draw into a pixmap of its own.
    fn local(&self) -> Self {
        Self {
            left: 0.0,
            top: 0.0,
            ..*self
        }
    }

    /// Pixel coordinates of a world point.
    pub fn to_pixel(&self, x: f64, y: f64) -> (f32, f32) {
        (
            self.left + (x - self.x_min) as f32 * self.scale,
            self.top + (self.y_max - y) as f32 * self.scale,
        )
    }

    fn rect(&self, x: [f64; 2], y: [f64; 2]) -> Option<Rect> {
        let (l, t) = self.to_pixel(x[0], y[1]);
        let (r, b) = self.to_pixel(x[1], y[0]);
        Rect::from_ltrb(l, t, r, b)
    }
}

/// The world box drawn without a crop: the tank (up to its view height) with its walls, and as
/// much room above an open tank as the walls are thick; [x0, x1, y0, y1].
pub fn world_box(scene: &Scene) -> [f64; 4] {
    let (d, w) = (scene.wall_thickness, scene.domain.width);
    [-d, w + d, -d, scene.view_height + d]
}

/// Layout of a single frame: header, scene with its axes, colour bar.
pub fn frame_layout(scene: &Scene, style: &FrameStyle) -> SceneLayout {
    SceneLayout::of_frame(scene, style, HEADER + names_below(scene, style.width))
}

/// The case name and dx, as the header shows them.
fn names(scene: &Scene) -> String {
    format!("{}, dx = {} m", scene.case_name, scene.dx)
}

/// Extra header height when the names do not fit beside the time label and go below it.
fn names_below(scene: &Scene, width: u32) -> f32 {
    let time = text_width("t = 00.00 s", TextStyle::Title) as f32;
    let room = width as f32 - 2.0 * MARGIN - time - 16.0;
    if text_width(&names(scene), TextStyle::Small) as f32 <= room {
        0.0
    } else {
        NAMES_LINE
    }
}

const NAMES_LINE: f32 = 20.0;

/// A single frame.
pub fn frame(snap: &Snapshot, style: &FrameStyle) -> Pixmap {
    let layout = frame_layout(&snap.scene, style);
    let height = (layout.top + layout.height + AXIS_BOTTOM + MARGIN).ceil() as u32;
    let mut pixmap = blank(style.width, height);
    header(&mut pixmap, snap, &layout, true);
    panel(&mut pixmap, snap, &layout, style, &own_content(snap, style));
    if style.view == View::Particles {
        colorbar(&mut pixmap, style, layout.top, layout.top + layout.height);
    }
    pixmap
}

/// The snapshots' frames stacked top to bottom with one colour bar for all.
pub fn sequence(snaps: &[Snapshot], style: &FrameStyle) -> Pixmap {
    let Some(first) = snaps.first() else {
        return blank(style.width, 1);
    };
    let first_layout = SceneLayout::of_frame(&first.scene, style, HEADER);
    let panel_height = HEADER + first_layout.height + AXIS_BOTTOM;
    let extra = names_below(&first.scene, style.width);
    let height = (extra + snaps.len() as f32 * panel_height + MARGIN).ceil() as u32;
    let mut pixmap = blank(style.width, height);
    for (k, snap) in snaps.iter().enumerate() {
        let top = extra + k as f32 * panel_height + HEADER;
        let layout = SceneLayout::of_frame(&snap.scene, style, top);
        header(&mut pixmap, snap, &layout, k == 0);
        panel(&mut pixmap, snap, &layout, style, &own_content(snap, style));
    }
    if style.view == View::Particles {
        colorbar(&mut pixmap, style, extra + HEADER, height as f32 - MARGIN);
    }
    pixmap
}

/// Several runs side by side: one column per run (headed by `columns`, what differs), one row
/// per time of `times` (headed by the time), every panel with its axes, one colour bar for all.
/// `cells[row][column]` is None where a run stopped before that time. Every panel shows the
/// same world box, that of the first snapshot's scene (the runs share a tank), so that
/// positions line up across a row. `style.width` is one column's width.
pub fn grid(
    title: &str,
    columns: &[String],
    times: &[f64],
    cells: &[Vec<Option<&Snapshot>>],
    style: &FrameStyle,
) -> Pixmap {
    let Some(first) = cells.iter().flatten().flatten().next() else {
        return blank(style.width, 1);
    };
    let world = style.world(&first.scene);
    let column = style.width as f32;
    let scene_width = column - AXIS_LEFT - MARGIN;
    let probe = SceneLayout::fit(world, 0.0, 0.0, scene_width);
    let row_height = HEADER + probe.height + AXIS_BOTTOM;
    let heading = TextStyle::Title.height() as f32 + 8.0;
    let top = MARGIN + heading + NAMES_LINE;
    let width = (MARGIN + columns.len() as f32 * column + style.colorbar_panel()).ceil() as u32;
    let height = (top + times.len() as f32 * row_height + MARGIN).ceil() as u32;
    let mut pixmap = blank(width, height);
    draw_title(&mut pixmap, title);
    for (c, name) in columns.iter().enumerate() {
        let left = MARGIN + c as f32 * column + AXIS_LEFT;
        let text = fit_text(name, scene_width);
        draw_text(
            &mut pixmap,
            &text,
            left + 0.5 * scene_width,
            MARGIN + heading,
            Anchor::TopCenter,
            TextStyle::Small,
            INK,
        );
    }
    for (r, &t) in times.iter().enumerate() {
        let row_top = top + r as f32 * row_height;
        time_label(&mut pixmap, t, row_top + 5.0);
        for (c, cell) in cells[r].iter().enumerate() {
            let left = MARGIN + c as f32 * column + AXIS_LEFT;
            let layout = SceneLayout::fit(world, left, row_top + HEADER, scene_width);
            match cell {
                Some(snap) => panel(&mut pixmap, snap, &layout, style, &own_content(snap, style)),
                None => {
                    let (x, y) = (left + 0.5 * scene_width, layout.top + 0.4 * layout.height);
                    draw_text(
                        &mut pixmap,
                        "(the run stopped before this time)",
                        x,
                        y,
                        Anchor::TopCenter,
                        TextStyle::Small,
                        INK,
                    );
                }
            }
        }
    }
    if style.view == View::Particles {
        colorbar(&mut pixmap, style, top + HEADER, height as f32 - MARGIN);
    }
    pixmap
}

/// The free surfaces of several runs drawn over each other, one panel per time of `times`,
/// each run in its colour of `colours`, named in a legend at the top. `cells[row][run]` as
/// for [`grid`]; `style.width` is the image's width.
pub fn outlines(
    title: &str,
    runs: &[String],
    colours: &[[u8; 3]],
    times: &[f64],
    cells: &[Vec<Option<&Snapshot>>],
    style: &FrameStyle,
) -> Pixmap {
    let Some(first) = cells.iter().flatten().flatten().next() else {
        return blank(style.width, 1);
    };
    let style = FrameStyle {
        view: View::Outline,
        ..*style
    };
    let world = style.world(&first.scene);
    let left = MARGIN + AXIS_LEFT;
    let scene_width = style.width as f32 - left - style.colorbar_panel();
    // The legend: a line of colour and the run's name, as many to a row as fit.
    let line = TextStyle::Small.height() as f32 + 6.0;
    let mut entries = Vec::new();
    let (mut x, mut y) = (MARGIN, MARGIN + TextStyle::Title.height() as f32 + 8.0);
    for (name, &colour) in runs.iter().zip(colours) {
        let w = 34.0 + text_width(name, TextStyle::Small) as f32 + 24.0;
        if x + w > style.width as f32 - MARGIN && x > MARGIN {
            x = MARGIN;
            y += line;
        }
        entries.push((x, y, name, colour));
        x += w;
    }
    let top = y + line + 4.0;
    let probe = SceneLayout::fit(world, left, 0.0, scene_width);
    let row_height = HEADER + probe.height + AXIS_BOTTOM;
    let height = (top + times.len() as f32 * row_height + MARGIN).ceil() as u32;
    let mut pixmap = blank(style.width, height);
    draw_title(&mut pixmap, title);
    for (x, y, name, colour) in entries {
        let mut pb = PathBuilder::new();
        pb.move_to(x, y + 0.5 * line - 3.0);
        pb.line_to(x + 26.0, y + 0.5 * line - 3.0);
        if let Some(path) = pb.finish() {
            pixmap.stroke_path(
                &path,
                &paint(colour),
                &surface_stroke(3.0),
                Transform::identity(),
                None,
            );
        }
        draw_text(
            &mut pixmap,
            name,
            x + 34.0,
            y,
            Anchor::TopLeft,
            TextStyle::Small,
            INK,
        );
    }
    for (r, &t) in times.iter().enumerate() {
        let row_top = top + r as f32 * row_height;
        time_label(&mut pixmap, t, row_top + 5.0);
        let surfaces: Vec<(&Snapshot, [u8; 3])> = cells[r]
            .iter()
            .zip(colours)
            .filter_map(|(cell, &c)| cell.map(|s| (s, c)))
            .collect();
        if let Some(&(walls, _)) = surfaces.first() {
            let layout = SceneLayout::fit(world, left, row_top + HEADER, scene_width);
            panel(
                &mut pixmap,
                walls,
                &layout,
                &style,
                &Content::Surfaces(surfaces),
            );
        }
    }
    pixmap
}

/// "t = 0.20 s" at the left margin, its top at `y`.
fn time_label(pixmap: &mut Pixmap, t: f64, y: f32) {
    let text = format!("t = {t:.2} s");
    draw_text(
        pixmap,
        &text,
        MARGIN,
        y,
        Anchor::TopLeft,
        TextStyle::Title,
        INK,
    );
}

/// A title at the top left, in the largest style in which it fits the image's width.
fn draw_title(pixmap: &mut Pixmap, title: &str) {
    let room = pixmap.width() as f32 - 2.0 * MARGIN;
    let style = [TextStyle::Title, TextStyle::Normal]
        .into_iter()
        .find(|&s| text_width(title, s) as f32 <= room)
        .unwrap_or(TextStyle::Small);
    let text = fit_text(title, room);
    draw_text(pixmap, &text, MARGIN, MARGIN, Anchor::TopLeft, style, INK);
}

/// `text`, cut with an ellipsis to fit `width` pixels in the small style.
fn fit_text(text: &str, width: f32) -> String {
    let room = (width / TextStyle::Small.advance() as f32) as usize;
    if text.chars().count() <= room {
        text.to_string()
    } else {
        let cut: String = text.chars().take(room.saturating_sub(3)).collect();
        format!("{cut}...")
    }
}

fn blank(width: u32, height: u32) -> Pixmap {
    let mut p = Pixmap::new(width.max(1), height.max(1)).expect("non-zero size");
    p.fill(rgb(BACKGROUND));
    p
}

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgba8(c[0], c[1], c[2], 255)
}

fn paint(c: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c[0], c[1], c[2], 255);
    p
}

/// Label band above a scene: the time at the left; if `with_names`, the case and dx at the
/// right, or on a line of their own below the time when the image is too narrow.
fn header(pixmap: &mut Pixmap, snap: &Snapshot, layout: &SceneLayout, with_names: bool) {
    let width = pixmap.width();
    let below = if with_names {
        names_below(&snap.scene, width)
    } else {
        0.0
    };
    let y = layout.top - HEADER - below + 5.0;
    let (left, right) = (MARGIN, width as f32 - MARGIN);
    time_label(pixmap, snap.t, y);
    if with_names {
        let text = names(&snap.scene);
        if below > 0.0 {
            let y = y + TextStyle::Title.height() as f32 + 2.0;
            draw_text(
                pixmap,
                &text,
                left,
                y,
                Anchor::TopLeft,
                TextStyle::Small,
                INK,
            );
        } else {
            draw_text(
                pixmap,
                &text,
                right,
                y + 6.0,
                Anchor::TopRight,
                TextStyle::Small,
                INK,
            );
        }
    }
}

/// What a panel shows of the fluid.
enum Content<'a> {
    /// The snapshot's particles, coloured by the style's field.
    Particles,
    /// Free surfaces, each in its colour.
    Surfaces(Vec<(&'a Snapshot, [u8; 3])>),
}

/// A snapshot's own content in `style`'s view.
fn own_content<'a>(snap: &'a Snapshot, style: &FrameStyle) -> Content<'a> {
    match style.view {
        View::Particles => Content::Particles,
        View::Outline => Content::Surfaces(vec![(snap, INK)]),
    }
}

/// One scene at `layout`: the content, then the solid walls and obstacles of `snap` over it, all
/// clipped to the scene's box; then its axes.
fn panel(
    pixmap: &mut Pixmap,
    snap: &Snapshot,
    layout: &SceneLayout,
    style: &FrameStyle,
    content: &Content,
) {
    let local = layout.local();
    let mut scene = blank(local.width as u32, local.height as u32);
    draw_trapped_air(&mut scene, snap, &local);
    match content {
        Content::Particles => {
            if style.show_air {
                draw_air(&mut scene, snap, &local);
            }
            draw_particles(&mut scene, snap, &local, style);
            // With air particles the water's surface is an interface: drawn, thin, over it.
            if !snap.air.is_empty() {
                let width = (0.2 * snap.scene.dx as f32 * local.scale).clamp(1.0, 2.0);
                draw_surface(&mut scene, snap, &local, INK, width);
            }
        }
        Content::Surfaces(surfaces) => {
            let width = (0.35 * snap.scene.dx as f32 * local.scale).clamp(1.5, 3.0);
            for (s, colour) in surfaces {
                draw_surface(&mut scene, s, &local, *colour, width);
            }
        }
    }
    draw_solids(&mut scene, snap, &local);
    pixmap.draw_pixmap(
        layout.left as i32,
        layout.top as i32,
        scene.as_ref(),
        &PixmapPaint::default(),
        Transform::identity(),
        None,
    );
    axes(pixmap, layout);
}

/// Air the water has trapped (`entrapped_air`), shaded pale blue under the particles, with its
/// gauge pressure beside it in kPa.
fn draw_trapped_air(pixmap: &mut Pixmap, snap: &Snapshot, layout: &SceneLayout) {
    if snap.trapped_air.is_empty() {
        return;
    }
    let mut path = PathBuilder::new();
    for &[x0, x1, y0, y1] in &snap.trapped_air {
        let (a, b) = (layout.to_pixel(x0, y1), layout.to_pixel(x1, y0));
        if let Some(r) = Rect::from_ltrb(a.0, a.1, b.0, b.1) {
            path.push_rect(r);
        }
    }
    if let Some(path) = path.finish() {
        pixmap.fill_path(
            &path,
            &paint(TRAPPED_AIR),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
    for &(centre, p) in &snap.bubbles {
        let (x, y) = layout.to_pixel(centre.x, centre.y);
        let text = format!("{:+.2} kPa", 1e-3 * p);
        let h = TextStyle::Small.height() as f32;
        draw_text(
            pixmap,
            &text,
            x,
            y - 0.5 * h,
            Anchor::TopCenter,
            TextStyle::Small,
            INK,
        );
    }
}

/// The air particles (`air`) as small pale discs: present, but not competing with the water.
fn draw_air(pixmap: &mut Pixmap, snap: &Snapshot, layout: &SceneLayout) {
    let radius = (0.3 * snap.scene.dx as f32 * layout.scale).max(0.5);
    let mut path = PathBuilder::new();
    for p in &snap.air {
        let (x, y) = layout.to_pixel(p.x, p.y);
        path.push_circle(x, y, radius);
    }
    if let Some(path) = path.finish() {
        pixmap.fill_path(
            &path,
            &paint(AIR_PARTICLES),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

/// Slabs of depth a side view of a run in space is drawn in, the farthest first.
const DEPTH_SLABS: usize = 8;

/// How far towards white the farthest slab's colours are faded (the nearest keep theirs).
const DEPTH_FADE: f64 = 0.6;

/// Particles as discs of diameter dx, coloured by the style's field; a side view of a run in
/// space slab by slab from the back, farther particles paler, so that the near ones hide them.
fn draw_particles(pixmap: &mut Pixmap, snap: &Snapshot, layout: &SceneLayout, style: &FrameStyle) {
    let values = style.field.values(snap);
    if snap.depth.is_empty() {
        return draw_particles_in(pixmap, snap, &values, layout, style, &|_| true, 0.0);
    }
    let (near, far) = snap
        .depth
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &d| {
            (a.min(d), b.max(d))
        });
    let span = (far - near).max(f64::MIN_POSITIVE);
    let slab = |d: f64| (((far - d) / span * DEPTH_SLABS as f64) as usize).min(DEPTH_SLABS - 1);
    for k in 0..DEPTH_SLABS {
        let fade = DEPTH_FADE * (1.0 - (k as f64 + 0.5) / DEPTH_SLABS as f64);
        draw_particles_in(
            pixmap,
            snap,
            &values,
            layout,
            style,
            &|i| slab(snap.depth[i]) == k,
            fade,
        );
    }
}

/// The particles `chosen` picks, coloured by their `values` of the style's field and faded by
/// `fade` towards white.
fn draw_particles_in(
    pixmap: &mut Pixmap,
    snap: &Snapshot,
    values: &[f64],
    layout: &SceneLayout,
    style: &FrameStyle,
    chosen: &dyn Fn(usize) -> bool,
    fade: f64,
) {
    // One path per colour level: 256 fills instead of one per particle.
    let mut levels: Vec<PathBuilder> = (0..256).map(|_| PathBuilder::new()).collect();
    let radius = (0.5 * snap.scene.dx as f32 * layout.scale).max(0.5);
    let (right, bottom) = (layout.width + radius, layout.height + radius);
    for (i, (p, &v)) in snap.pos.iter().zip(values).enumerate() {
        let (x, y) = layout.to_pixel(p.x, p.y);
        if x < -radius || x > right || y < -radius || y > bottom || !chosen(i) {
            continue;
        }
        let level = (style.range.unit(v) * 255.0).round() as usize;
        levels[level].push_circle(x, y, radius);
    }
    for (level, builder) in levels.into_iter().enumerate() {
        if let Some(path) = builder.finish() {
            let mut c = viridis(level as f64 / 255.0);
            if fade > 0.0 {
                c = c.map(|v| (f64::from(v) + fade * (255.0 - f64::from(v))).round() as u8);
            }
            pixmap.fill_path(
                &path,
                &paint(c),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}

fn surface_stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        ..Default::default()
    }
}

/// The snapshot's free surface as a line of `colour`.
fn draw_surface(
    pixmap: &mut Pixmap,
    snap: &Snapshot,
    layout: &SceneLayout,
    colour: [u8; 3],
    width: f32,
) {
    let mut pb = PathBuilder::new();
    for [a, b] in snap.surface() {
        let (ax, ay) = layout.to_pixel(a[0], a[1]);
        let (bx, by) = layout.to_pixel(b[0], b[1]);
        pb.move_to(ax, ay);
        pb.line_to(bx, by);
    }
    if let Some(path) = pb.finish() {
        pixmap.stroke_path(
            &path,
            &paint(colour),
            &surface_stroke(width),
            Transform::identity(),
            None,
        );
    }
}

/// The tank's walls and the obstacles where they are at the snapshot's time.
fn draw_solids(pixmap: &mut Pixmap, snap: &Snapshot, layout: &SceneLayout) {
    let scene = &snap.scene;
    let d = scene.wall_thickness;
    let dom = &scene.domain;
    let (w, h) = (dom.width, scene.view_height);
    let top = if dom.roof { h + d } else { h };
    let mut solids = vec![
        ([-d, w + d], [-d, 0.0]),
        ([-d, 0.0], [0.0, top]),
        ([w, w + d], [0.0, top]),
    ];
    if dom.roof {
        solids.push(([0.0, w], [h, h + d]));
    }
    let wall = paint(WALL);
    // Obstacles at rest are rectangles; moving ones and plates are drawn where they are now.
    let mut moving = PathBuilder::new();
    let mut free = snap.free_placements().into_iter();
    for o in &dom.solids {
        let at = o.free.as_ref().and_then(|_| free.next());
        match (&o.shape, o.moves()) {
            (Shape::Rect(r), false) => solids.push((r.x, r.y)),
            _ => {
                let c: Vec<(f32, f32)> = o
                    .outline(snap.t, at)
                    .into_iter()
                    .map(|p| layout.to_pixel(p.x, p.y))
                    .collect();
                moving.move_to(c[0].0, c[0].1);
                for (x, y) in &c[1..] {
                    moving.line_to(*x, *y);
                }
                moving.close();
            }
        }
    }
    for (x, y) in solids {
        if let Some(r) = layout.rect(x, y) {
            pixmap.fill_rect(r, &wall, Transform::identity(), None);
        }
    }
    if let Some(path) = moving.finish() {
        pixmap.fill_path(&path, &wall, FillRule::Winding, Transform::identity(), None);
    }
}

/// A thin frame round the scene with ticks in metres below and left of it, the last tick of
/// each axis labelled with its unit.
fn axes(pixmap: &mut Pixmap, layout: &SceneLayout) {
    let ink = paint(INK);
    let (l, t) = (layout.left, layout.top);
    let (r, b) = (l + layout.width, t + layout.height);
    if let Some(rect) = Rect::from_ltrb(l - 0.5, t - 0.5, r + 0.5, b + 0.5) {
        let stroke = Stroke {
            width: 1.0,
            ..Default::default()
        };
        pixmap.stroke_path(
            &PathBuilder::from_rect(rect),
            &ink,
            &stroke,
            Transform::identity(),
            None,
        );
    }
    let [x0, x1, y0, y1] = layout.world();
    let tick = |pixmap: &mut Pixmap, rect: Option<Rect>| {
        if let Some(rect) = rect {
            pixmap.fill_rect(rect, &ink, Transform::identity(), None);
        }
    };
    let (xs, step) = nice_ticks(x0, x1, (layout.width / 110.0).clamp(2.0, 10.0) as usize);
    let n = xs.len();
    for (k, x) in xs.into_iter().enumerate() {
        let (px, _) = layout.to_pixel(x, y0);
        tick(pixmap, Rect::from_xywh(px - 0.5, b, 1.0, 5.0));
        let unit = if k + 1 == n { " m" } else { "" };
        let label = format!("{}{unit}", format_tick(x, step));
        draw_text(
            pixmap,
            &label,
            px,
            b + 7.0,
            Anchor::TopCenter,
            TextStyle::Small,
            INK,
        );
    }
    let (ys, step) = nice_ticks(y0, y1, (layout.height / 70.0).clamp(2.0, 8.0) as usize);
    let n = ys.len();
    for (k, y) in ys.into_iter().enumerate() {
        let (_, py) = layout.to_pixel(x0, y);
        tick(pixmap, Rect::from_xywh(l - 5.0, py - 0.5, 5.0, 1.0));
        let unit = if k + 1 == n { " m" } else { "" };
        let label = format!("{}{unit}", format_tick(y, step));
        draw_text(
            pixmap,
            &label,
            l - 7.0,
            py,
            Anchor::MiddleRight,
            TextStyle::Small,
            INK,
        );
    }
}

/// A vertical colour bar from `top` to `bottom` in the right-hand panel, its title above.
fn colorbar(pixmap: &mut Pixmap, style: &FrameStyle, top: f32, bottom: f32) {
    let x = pixmap.width() as f32 - COLORBAR_PANEL + 18.0;
    let bar_top = top + 26.0;
    let bar_bottom = (bottom - 10.0).max(bar_top + 60.0);
    draw_text(
        pixmap,
        style.field.label(),
        x - 6.0,
        top,
        Anchor::TopLeft,
        TextStyle::Small,
        INK,
    );
    let n = (bar_bottom - bar_top).round() as i32;
    for i in 0..n {
        let u = 1.0 - (i as f64 + 0.5) / n as f64;
        if let Some(r) = Rect::from_xywh(x, bar_top + i as f32, BAR_WIDTH, 1.0) {
            pixmap.fill_rect(r, &paint(viridis(u)), Transform::identity(), None);
        }
    }
    let frame = PathBuilder::from_rect(
        Rect::from_ltrb(x, bar_top, x + BAR_WIDTH, bar_bottom).expect("positive bar"),
    );
    let stroke = tiny_skia::Stroke {
        width: 1.0,
        ..Default::default()
    };
    pixmap.stroke_path(&frame, &paint(INK), &stroke, Transform::identity(), None);
    let range = style.range;
    let (ticks, step) = nice_ticks(range.lo, range.hi, 6);
    for v in ticks {
        let y = bar_bottom - range.unit(v) as f32 * (bar_bottom - bar_top);
        if let Some(r) = Rect::from_xywh(x + BAR_WIDTH, y - 0.5, 5.0, 1.0) {
            pixmap.fill_rect(r, &paint(INK), Transform::identity(), None);
        }
        let label = format_tick(v, step);
        let lx = x + BAR_WIDTH + 8.0;
        draw_text(
            pixmap,
            &label,
            lx,
            y,
            Anchor::MiddleLeft,
            TextStyle::Small,
            INK,
        );
    }
}
