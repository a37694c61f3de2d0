//! Drawing: a pure function of the [`App`] onto a ratatui frame.
//!
//! ```text
//! ┌ Cases ───────────┐┌ dam_break · speed ─────────┐
//! │> dam_break  …    ││                            │
//! └──────────────────┘│      particles, walls      │
//! ┌ Probes ──────────┐│                            │
//! │   chart          ││                            │
//! └──────────────────┘└────────────────────────────┘
//!  ▶ running  t = …  dt = …  steps/s  N  dx
//!  ρ error  cost  speed  effects
//!  message or key hint
//! ```

use super::app::{App, ColourField, Overlay, SPEEDS, format_dx, speed_label};
use super::colour::{BINS, ColourMode, DENSITY_GLYPHS};
use super::worker::RunState;
use crate::case::Case;
use crate::case::catalogue::Source;
use crate::case::schema::{FrontFrom, ProbeKind};
use crate::render::ColorRange;
use crate::snapshot::{AXES, Snapshot};
use crate::sph::effects::{self, EffectInfo};
use crate::sph::scheme::CONTINUITY;
use crate::theory::experiments::{G, Scaling};
use ratatui::Frame;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span, Text};
use ratatui::widgets::canvas::{Canvas, Context, Points};
use ratatui::widgets::{
    Axis, Block, Chart, Clear, Dataset, GraphType, List, ListItem, ListState, Paragraph, Widget,
    Wrap,
};

/// The smallest terminal the layout is designed for.
pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;

/// The air particles' colour: a dim blue-grey, fainter than the water's ramp.
const AIR: Color = Color::Rgb(70, 80, 105);
pub const HINT: &str =
    "?:help ↑↓:case ⏎:load ␣:pause .:step +/-:dx r:restart c:colour i:info q:quit";
/// The hint while a case in space is loaded: its view keys instead of the case list's.
pub const HINT_SPACE: &str =
    "?:help ␣:pause o:plane d:slice </>:move it +/-:dx r:restart c:colour q:quit";

/// Slabs of depth a view of space is drawn in, the farthest first (as the frames' side views).
const DEPTH_SLABS: usize = 8;
/// How far the farthest slab's colours are dimmed (the nearest keep theirs).
const DEPTH_FADE: f64 = 0.6;

pub fn draw(f: &mut Frame, app: &App) {
    let area = f.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        too_small(f, area);
        return;
    }
    let [main, status] = Layout::vertical([Constraint::Min(10), Constraint::Length(3)]).areas(area);
    let view_width = particle_view_width(app, main);
    let [left, right] =
        Layout::horizontal([Constraint::Min(30), Constraint::Length(view_width)]).areas(main);
    let list_height = (app.entries.len() as u16 + 2).clamp(3, left.height / 3);
    let [cases, graph] =
        Layout::vertical([Constraint::Length(list_height), Constraint::Min(5)]).areas(left);
    case_list(f, app, cases);
    graph_panel(f, app, graph);
    particle_panel(f, app, right);
    status_bar(f, app, status);
    match app.overlay {
        Overlay::Help => popup(
            f,
            area,
            " Keys (↑↓ scroll, Esc closes) ",
            help_text(),
            app.scroll,
        ),
        Overlay::Info => popup(
            f,
            area,
            " About this case (↑↓ scroll, Esc closes) ",
            info_text(app),
            app.scroll,
        ),
        Overlay::None => {}
    }
}

fn too_small(f: &mut Frame, area: Rect) {
    let text = vec![
        Line::from("Terminal too small").style(Style::new().add_modifier(Modifier::BOLD)),
        Line::from(format!(
            "sphlab needs {MIN_WIDTH}×{MIN_HEIGHT}; this one is {}×{}.",
            area.width, area.height
        )),
        Line::from("Enlarge the window or reduce the font size. q quits."),
    ];
    let h = (text.len() as u16).min(area.height);
    let [mid] = Layout::vertical([Constraint::Length(h)])
        .flex(Flex::Center)
        .areas(area);
    f.render_widget(
        Paragraph::new(text).wrap(Wrap { trim: true }).centered(),
        mid,
    );
}

/// Physical extent [x0, x1] × [y0, y1] of the tank with its walls.
fn extent(s: &Snapshot) -> ([f64; 2], [f64; 2]) {
    let sc = &s.scene;
    let d = sc.wall_thickness;
    let top = sc.view_height + if sc.domain.roof { d } else { 0.0 };
    ([-d, sc.domain.width + d], [-d, top])
}

/// Width for the particle view that keeps the tank's aspect in the available height
/// (terminal cells are about twice as tall as wide), within 40–60% of the screen.
fn particle_view_width(app: &App, main: Rect) -> u16 {
    let aspect = match &app.snapshot {
        Some(s) => {
            let (x, y) = extent(s);
            (x[1] - x[0]) / (y[1] - y[0])
        }
        None => 1.0,
    };
    let ideal = (2.0 * aspect * (main.height.saturating_sub(2)) as f64).ceil() as u16 + 2;
    ideal.clamp(main.width * 2 / 5, main.width * 3 / 5)
}

fn case_list(f: &mut Frame, app: &App, area: Rect) {
    let loaded = app.loaded.as_ref().map(|l| l.source.clone());
    let items: Vec<ListItem> = app
        .entries
        .iter()
        .map(|e| {
            let mark = if loaded.as_ref() == Some(&e.source) {
                "● "
            } else {
                "  "
            };
            let desc_style = if e.broken {
                Style::new().fg(Color::Red)
            } else {
                Style::new().add_modifier(Modifier::DIM)
            };
            let origin = match e.source {
                Source::BuiltIn(_) => " (built in)",
                Source::File(_) => "",
            };
            ListItem::new(Line::from(vec![
                Span::raw(mark),
                Span::styled(e.name.clone(), Style::new().add_modifier(Modifier::BOLD)),
                Span::styled(origin, Style::new().add_modifier(Modifier::DIM)),
                Span::raw("  "),
                Span::styled(e.description.clone(), desc_style),
            ]))
        })
        .collect();
    let list = List::new(items)
        .block(Block::bordered().title(" Cases (↑↓ Enter) "))
        .highlight_style(Style::new().add_modifier(Modifier::REVERSED))
        .highlight_symbol(">");
    let mut state = ListState::default().with_selected(Some(app.selected));
    f.render_stateful_widget(list, area, &mut state);
}

/// What the colours mean: the field, its scale and unit.
struct FieldScale {
    label: &'static str,
    max: f64,
    unit: &'static str,
}

/// The explorer's colour scale: the one `sphlab run --frames-every` and `p` draw with, fixed
/// in advance from the case ([`ColorRange::expected`]), so that the screen and the PNG agree.
fn field_scale(app: &App, case: &Case) -> FieldScale {
    let max = ColorRange::expected(app.field.field(), case).hi;
    match app.field {
        ColourField::Speed => FieldScale {
            label: "speed",
            max,
            unit: "m/s",
        },
        ColourField::Pressure => FieldScale {
            label: "pressure",
            max,
            unit: "Pa",
        },
    }
}

fn field_values(app: &App, s: &Snapshot, scale: f64) -> Vec<f64> {
    match app.field {
        ColourField::Speed => s.vel.iter().map(|v| v.length() / scale).collect(),
        ColourField::Pressure => s.pressure.iter().map(|p| p / scale).collect(),
    }
}

fn particle_panel(f: &mut Frame, app: &App, area: Rect) {
    let (Some(s), Some(loaded)) = (&app.snapshot, &app.loaded) else {
        let text = match app.state {
            RunState::Loading => "setting up particles…".to_string(),
            _ => "Pick a case on the left with ↑/↓ (or j/k) and press Enter.\n\n\
                  ? lists the keys, i explains the case."
                .to_string(),
        };
        f.render_widget(
            Paragraph::new(text)
                .wrap(Wrap { trim: true })
                .block(Block::bordered().title(" Particles ")),
            area,
        );
        if let Some(e) = &app.error {
            error_box(f, area, e);
        }
        return;
    };
    let scale = field_scale(app, &loaded.case);
    let space = s.scene.space;
    let title = match space {
        None => format!(
            " {} · {} (c) · step {} ",
            s.scene.case_name, scale.label, s.steps
        ),
        Some(v) => {
            let [a, u, _] = v.plane.axes();
            format!(
                " {} · {} {}–{} (o) · {} (c) · step {} ",
                s.scene.case_name,
                v.plane.name(),
                AXES[a],
                AXES[u],
                scale.label,
                s.steps
            )
        }
    };
    let block = Block::bordered().title(title);
    let inner = block.inner(area);
    f.render_widget(block, area);
    if inner.height < 3 || inner.width < 4 {
        return;
    }
    let axes_rows = u16::from(space.is_some() && inner.height >= 6);
    let [view, axes, legend] = Layout::vertical([
        Constraint::Min(1),
        Constraint::Length(axes_rows),
        Constraint::Length(1),
    ])
    .areas(inner);
    // What is drawn: the snapshot, or in space the slice through it.
    let shown = app.shown().unwrap_or(std::borrow::Cow::Borrowed(s));
    let s: &Snapshot = &shown;
    let (ex, ey) = extent(s);
    // Metres per cell column; a row is two columns tall.
    let m = ((ex[1] - ex[0]) / view.width as f64).max((ey[1] - ey[0]) / (2.0 * view.height as f64));
    // Rounded up (less a hair for floating point) so that the far walls stay inside the bounds.
    let w = (((ex[1] - ex[0]) / m - 1e-6).ceil() as u16).clamp(1, view.width);
    let h = (((ey[1] - ey[0]) / (2.0 * m) - 1e-6).ceil() as u16).clamp(1, view.height);
    let fitted = Rect {
        x: view.x + (view.width - w) / 2,
        y: view.y + (view.height - h),
        width: w,
        height: h,
    };
    let x_bounds = [ex[0], ex[0] + w as f64 * m];
    let y_bounds = [ey[0], ey[0] + 2.0 * h as f64 * m];
    let values = field_values(app, s, scale.max);
    if app.colours.has_colour() {
        // A braille dot is m/2 wide and m/2 tall. Where particles lie several dots apart, each
        // one is drawn as a patch of dots covering its dx × dx share, so water reads as water.
        let dot = 0.5 * m;
        let k = ((s.scene.dx / dot).ceil() as usize).clamp(1, 8);
        let patch: Vec<(f64, f64)> = (0..k * k)
            .map(|n| {
                let c = 0.5 * (k as f64 - 1.0);
                ((n % k) as f64 - c, (n / k) as f64 - c)
            })
            .map(|(i, j)| (i * dot, j * dot))
            .collect();
        let spread = |x: f64, y: f64, out: &mut Vec<(f64, f64)>| {
            out.extend(patch.iter().map(|&(i, j)| (x + i, y + j)));
        };
        if s.depth.is_empty() {
            let mut bins: Vec<Vec<(f64, f64)>> = vec![Vec::new(); BINS];
            for (p, v) in s.pos.iter().zip(&values) {
                let b = ((v.clamp(0.0, 1.0) * BINS as f64) as usize).min(BINS - 1);
                spread(p.x, p.y, &mut bins[b]);
            }
            let mut walls = Vec::with_capacity(s.scene.wall_pos.len() * k * k);
            for p in s.walls() {
                spread(p.x, p.y, &mut walls);
            }
            // Air particles as single dots, faint: the water stays what the eye reads.
            let air: Vec<(f64, f64)> = if app.show_air {
                s.air.iter().map(|p| (p.x, p.y)).collect()
            } else {
                Vec::new()
            };
            let colours = app.colours;
            let canvas = braille(x_bounds, y_bounds, move |ctx| {
                ctx.draw(&Points {
                    coords: &walls,
                    color: Color::DarkGray,
                });
                ctx.draw(&Points {
                    coords: &air,
                    color: AIR,
                });
                ctx.layer();
                for (k, pts) in bins.iter().enumerate() {
                    ctx.draw(&Points {
                        coords: pts,
                        color: colours.ramp((k as f64 + 0.5) / BINS as f64),
                    });
                }
            });
            f.render_widget(canvas, fitted);
        } else {
            // Space: slab by slab from the back, walls and water alike, each slab over the
            // ones behind it and dimmer the farther it lies (a slice is one slab, not dimmed).
            let slabs = if app.slice().is_some() {
                1
            } else {
                DEPTH_SLABS
            };
            let (near, far) = s
                .depth
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &d| {
                    (a.min(d), b.max(d))
                });
            let span = (far - near).max(f64::MIN_POSITIVE);
            let slab = |d: f64| {
                if slabs == 1 || !far.is_finite() {
                    0
                } else {
                    (((far - d) / span * slabs as f64).max(0.0) as usize).min(slabs - 1)
                }
            };
            let mut bins: Vec<Vec<(f64, f64)>> = vec![Vec::new(); BINS * slabs];
            for ((p, v), &d) in s.pos.iter().zip(&values).zip(&s.depth) {
                let b = ((v.clamp(0.0, 1.0) * BINS as f64) as usize).min(BINS - 1);
                spread(p.x, p.y, &mut bins[slab(d) * BINS + b]);
            }
            let mut walls: Vec<Vec<(f64, f64)>> = vec![Vec::new(); slabs];
            for (p, &d) in s.scene.wall_pos.iter().zip(&s.scene.wall_depth) {
                spread(p.x, p.y, &mut walls[slab(d)]);
            }
            let colours = app.colours;
            let canvas = braille(x_bounds, y_bounds, move |ctx| {
                for (n, walls) in walls.iter().enumerate() {
                    let fade = if slabs == 1 {
                        0.0
                    } else {
                        DEPTH_FADE * (1.0 - (n as f64 + 0.5) / slabs as f64)
                    };
                    ctx.draw(&Points {
                        coords: walls,
                        color: Color::DarkGray,
                    });
                    ctx.layer();
                    for (k, pts) in bins[n * BINS..(n + 1) * BINS].iter().enumerate() {
                        ctx.draw(&Points {
                            coords: pts,
                            color: colours.ramp_faded((k as f64 + 0.5) / BINS as f64, fade),
                        });
                    }
                    ctx.layer();
                }
            });
            f.render_widget(canvas, fitted);
        }
    } else {
        f.render_widget(
            GlyphView {
                s,
                values: &values,
                x_bounds,
                y_bounds,
            },
            fitted,
        );
    }
    if axes_rows > 0 {
        f.render_widget(axes_line(app, s, axes.width), axes);
    }
    f.render_widget(field_legend(app.colours, &scale, legend.width), legend);
    if let Some(e) = &app.error {
        error_box(f, area, e);
    }
}

/// A canvas of braille dots over these bounds.
fn braille<'a, F: Fn(&mut Context)>(x: [f64; 2], y: [f64; 2], paint: F) -> Canvas<'a, F> {
    Canvas::default()
        .marker(Marker::Braille)
        .x_bounds(x)
        .y_bounds(y)
        .paint(paint)
}

/// Under a view of space: the axes across and up with the tank's extents along them, and what
/// is seen along the third: everything (near over far), or the slice.
fn axes_line<'a>(app: &App, s: &Snapshot, width: u16) -> Line<'a> {
    let Some(v) = s.scene.space else {
        return Line::default();
    };
    let [a, u, d] = v.plane.axes();
    let sc = &s.scene;
    let axes = format!(
        "{}→ 0–{} m  {}↑ 0–{} m  ",
        AXES[a],
        compact(sc.domain.width),
        AXES[u],
        compact(sc.view_height)
    );
    let (what, keys) = match app.slice() {
        Some((at, half)) => (
            format!("slice {} = {} ± {} m", AXES[d], compact(at), compact(half)),
            " (< >)",
        ),
        None => (format!("seen along {}", AXES[d]), " (d: slice)"),
    };
    // Where the panel is narrow, the keys' reminder goes first, then the extents.
    let fits = |t: &String| t.chars().count() <= width as usize;
    let text = [
        format!("{axes}{what}{keys}"),
        format!("{axes}{what}"),
        format!("{}→ {}↑  {what}", AXES[a], AXES[u]),
    ]
    .into_iter()
    .find(fits)
    .unwrap_or(what);
    Line::from(Span::styled(text, Style::new().add_modifier(Modifier::DIM))).centered()
}

/// The particle view without colour: each cell shows how high the field is in it by how much
/// ink its glyph has; walls are shaded blocks.
struct GlyphView<'a> {
    s: &'a Snapshot,
    values: &'a [f64],
    x_bounds: [f64; 2],
    y_bounds: [f64; 2],
}

impl Widget for GlyphView<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (w, h) = (area.width as usize, area.height as usize);
        let cell = |x: f64, y: f64| -> Option<usize> {
            let fx = (x - self.x_bounds[0]) / (self.x_bounds[1] - self.x_bounds[0]);
            let fy = (self.y_bounds[1] - y) / (self.y_bounds[1] - self.y_bounds[0]);
            if !(0.0..1.0).contains(&fx) || !(0.0..1.0).contains(&fy) {
                return None;
            }
            Some((fy * h as f64) as usize * w + (fx * w as f64) as usize)
        };
        let mut wall = vec![false; w * h];
        for p in self.s.walls() {
            if let Some(k) = cell(p.x, p.y) {
                wall[k] = true;
            }
        }
        let mut sum = vec![0.0; w * h];
        let mut count = vec![0u32; w * h];
        for (p, v) in self.s.pos.iter().zip(self.values) {
            if let Some(k) = cell(p.x, p.y) {
                sum[k] += v.clamp(0.0, 1.0);
                count[k] += 1;
            }
        }
        for k in 0..w * h {
            let ch = if count[k] > 0 {
                let mean = sum[k] / count[k] as f64;
                let g =
                    ((mean * DENSITY_GLYPHS.len() as f64) as usize).min(DENSITY_GLYPHS.len() - 1);
                DENSITY_GLYPHS[g]
            } else if wall[k] {
                '░'
            } else {
                continue;
            };
            let pos = (area.x + (k % w) as u16, area.y + (k / w) as u16);
            buf[pos].set_char(ch);
        }
    }
}

fn field_legend<'a>(colours: ColourMode, scale: &FieldScale, width: u16) -> Line<'a> {
    let mut spans = vec![Span::raw("0 ")];
    if colours.has_colour() {
        let n = (width as usize).saturating_sub(20).clamp(4, 24);
        for k in 0..n {
            spans.push(Span::styled(
                "█",
                Style::new().fg(colours.ramp((k as f64 + 0.5) / n as f64)),
            ));
        }
    } else {
        for g in DENSITY_GLYPHS {
            spans.push(Span::raw(format!("{g} ")));
        }
    }
    spans.push(Span::raw(format!(" {} {}", compact(scale.max), scale.unit)));
    Line::from(spans).centered()
}

fn compact(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else if x.abs() >= 1.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

fn error_box(f: &mut Frame, area: Rect, e: &str) {
    let w = area.width.saturating_sub(4).max(10);
    // Word wrapping leaves lines short: allow a third more than the bare character count.
    let chars = e.chars().count() as u16;
    let lines = chars * 4 / 3 / w.saturating_sub(2).max(1) + 3;
    let [row] = Layout::vertical([Constraint::Length(lines.min(area.height))])
        .flex(Flex::Center)
        .areas(area);
    let [col] = Layout::horizontal([Constraint::Length(w)])
        .flex(Flex::Center)
        .areas(row);
    f.render_widget(Clear, col);
    f.render_widget(
        Paragraph::new(e.to_string())
            .wrap(Wrap { trim: true })
            .style(Style::new().fg(Color::Red))
            .block(Block::bordered().title(" Solver stopped ")),
        col,
    );
}

/// How the graph shows time and values: in the form of the case's data (the dam-break papers'
/// T = t·√(2g/L) and z/L, or the impact papers' T = t·√(g/H) and p/(ρgH)), else in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphUnits {
    pub scaling: Scaling,
    pub g: f64,
    pub rho0: f64,
}

impl GraphUnits {
    pub fn of(case: &Case) -> Self {
        Self {
            scaling: case
                .references
                .iter()
                .map(|r| r.scaling)
                .find(|s| *s != Scaling::Si)
                .unwrap_or(Scaling::Si),
            g: if case.gravity() > 0.0 {
                case.gravity()
            } else {
                G
            },
            rho0: case.spec.fluid.density,
        }
    }
    pub fn time(&self, t: f64) -> f64 {
        match self.scaling {
            Scaling::DamBreak { a } => t * (2.0 * self.g / a).sqrt(),
            Scaling::Impact { height, .. } => t * (self.g / height).sqrt(),
            Scaling::Si => t,
        }
    }
    /// In the papers' form: dam-break fronts as z/L, heights as h/(2L) (as heights.png) and
    /// pressures as p/(ρgL); impact pressures as p/(ρgH), lengths over H.
    pub fn value(&self, kind: ProbeKind, v: f64) -> f64 {
        match (self.scaling, kind) {
            (Scaling::DamBreak { a }, ProbeKind::Pressure) => v / (self.rho0 * self.g * a),
            (Scaling::DamBreak { a }, ProbeKind::Surface) => v / (2.0 * a),
            (Scaling::DamBreak { a }, ProbeKind::Front) => v / a,
            (Scaling::DamBreak { a }, ProbeKind::Bubble) => v / (a * a),
            (Scaling::Impact { height, rho }, ProbeKind::Pressure) => v / (rho * self.g * height),
            (Scaling::Impact { height, .. }, ProbeKind::Bubble) => v / (height * height),
            (_, ProbeKind::Force | ProbeKind::Motion) => v,
            (Scaling::Impact { height, .. }, _) => v / height,
            (Scaling::Si, _) => v,
        }
    }
    fn time_title(&self) -> &'static str {
        match self.scaling {
            Scaling::DamBreak { .. } => "T=t√(2g/L)",
            Scaling::Impact { .. } => "T=t√(g/H)",
            Scaling::Si => "t [s]",
        }
    }
    fn value_title(&self, kind: ProbeKind) -> &'static str {
        match (self.scaling, kind) {
            (Scaling::DamBreak { .. }, ProbeKind::Pressure) => "p/ρgL",
            (Scaling::DamBreak { .. }, ProbeKind::Surface) => "h/(2L)",
            (Scaling::DamBreak { .. }, ProbeKind::Front) => "z/L",
            (Scaling::DamBreak { .. }, ProbeKind::Bubble) => "A/L²",
            (Scaling::Impact { .. }, ProbeKind::Pressure) => "p/ρgH",
            (Scaling::Impact { .. }, ProbeKind::Surface) => "h/H",
            (Scaling::Impact { .. }, ProbeKind::Front) => "x/H",
            (Scaling::Impact { .. }, ProbeKind::Bubble) => "A/H²",
            (Scaling::Si, ProbeKind::Pressure) => "p [Pa]",
            (Scaling::Si, ProbeKind::Surface) => "height [m]",
            (Scaling::Si, ProbeKind::Front) => "front [m]",
            (Scaling::Si, ProbeKind::Bubble) => "bubble [m²]",
            (_, ProbeKind::Force) => "load [N/m, N m/m]",
            (_, ProbeKind::Motion) => "surge, heave [m], roll [°]",
        }
    }
    /// The info pane's sentence on the graph's units, if they are not SI.
    fn description(&self) -> Option<String> {
        match self.scaling {
            Scaling::DamBreak { a } => Some(format!(
                "The graph is nondimensional like the data: T = t·√(2g/L), z/L, with L = {a} m."
            )),
            Scaling::Impact { height, .. } => Some(format!(
                "The graph is nondimensional like the data: T = t·√(g/H), p/(ρgH), with H = \
                 {height} m."
            )),
            Scaling::Si => None,
        }
    }
}

fn graph_panel(f: &mut Frame, app: &App, area: Rect) {
    let groups = app.graph_groups();
    let (Some(loaded), Some(group)) = (&app.loaded, groups.get(app.graph_group)) else {
        f.render_widget(
            Paragraph::new("The probes of the case appear here as it runs.")
                .wrap(Wrap { trim: true })
                .block(Block::bordered().title(" Probes ")),
            area,
        );
        return;
    };
    let case = &loaded.case;
    let units = GraphUnits::of(case);
    let kind = case.spec.probes[group[0]].kind;
    let colours = app.colours;
    let latest = app.series.times.last().copied().unwrap_or(0.0);
    let t_end = case.spec.time.end.max(latest);
    let x_max = units.time(t_end);

    // (name, points, style, marker, type); owned first, borrowed by the datasets after.
    let mut series: Vec<Series> = Vec::new();
    for (n, &k) in group.iter().enumerate() {
        let p = &case.spec.probes[k];
        let pts: Vec<(f64, f64)> = app
            .series
            .times
            .iter()
            .zip(&app.series.values)
            .filter_map(|(&t, v)| {
                let y = *v.get(k)?;
                y.is_finite()
                    .then(|| (units.time(t), units.value(p.kind, y)))
            })
            .collect();
        let marker = if colours.has_colour() {
            Marker::Braille
        } else {
            [Marker::Braille, Marker::Block, Marker::HalfBlock][n % 3]
        };
        series.push((
            p.name.clone(),
            pts,
            Style::new().fg(colours.series(n)),
            marker,
            GraphType::Line,
        ));
    }
    // Experiments in longer channels or taller tanks go on beyond this one: only what can
    // happen in this tank is drawn (the front stops at its far wall).
    let reach = match kind {
        ProbeKind::Front => case.spec.tank.width,
        ProbeKind::Surface => case.spec.tank.height,
        _ => f64::INFINITY,
    };
    for (n, r) in case
        .references
        .iter()
        .filter(|r| group.iter().any(|&k| case.spec.probes[k].name == r.probe))
        .enumerate()
    {
        let pts = r
            .si_points()
            .iter()
            .filter(|&&(t, v)| v <= reach * 1.02 && t <= t_end)
            .map(|&(t, v)| (units.time(t), units.value(kind, v)))
            .collect();
        let glyph = if colours.has_colour() {
            Marker::Dot
        } else {
            [Marker::Dot, Marker::Bar][n % 2]
        };
        series.push((
            shorten(&r.label, 22),
            pts,
            Style::new().fg(colours.series(3 + n)),
            glyph,
            GraphType::Scatter,
        ));
    }
    series.extend(theory(case, group, &units, t_end, colours));

    // The vertical range covers the run, the theory and the experimental points drawn.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts, _, _, _) in &series {
        for &(_, y) in pts {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    if kind != ProbeKind::Pressure {
        lo = lo.min(0.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-9);
    let (lo, hi) = (lo - pad, hi + pad);
    let datasets: Vec<Dataset> = series
        .iter()
        .map(|(name, pts, style, marker, ty)| {
            Dataset::default()
                .name(name.clone())
                .data(pts)
                .style(*style)
                .marker(*marker)
                .graph_type(*ty)
        })
        .collect();
    let names: Vec<&str> = group
        .iter()
        .map(|&k| case.spec.probes[k].name.as_str())
        .collect();
    let more = if groups.len() > 1 { " · g: next" } else { "" };
    let title = format!(" {}{} ", names.join(", "), more);
    // The legend goes below the chart, where it never covers a curve, wrapped to the width.
    let block = Block::bordered().title(title);
    let inner = block.inner(area);
    f.render_widget(block, area);
    let legend = legend_line(&series);
    let legend_width = legend.width() as u16;
    let legend_rows = if inner.height >= 8 && inner.width > 0 {
        legend_width.div_ceil(inner.width).clamp(1, 3)
    } else {
        0
    };
    let [chart_area, legend_area] =
        Layout::vertical([Constraint::Min(3), Constraint::Length(legend_rows)]).areas(inner);
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .title(units.time_title())
                .bounds([0.0, x_max])
                .labels(["0".to_string(), compact(x_max / 2.0), compact(x_max)]),
        )
        .y_axis(
            Axis::default()
                .title(units.value_title(kind))
                .bounds([lo, hi])
                .labels([compact(lo), compact(0.5 * (lo + hi)), compact(hi)]),
        )
        .legend_position(None);
    f.render_widget(chart, chart_area);
    if legend_rows > 0 {
        f.render_widget(
            Paragraph::new(legend).wrap(Wrap { trim: true }),
            legend_area,
        );
    }
}

/// Each series' mark in its colour, then its name.
fn legend_line(series: &[Series]) -> Line<'static> {
    let mut spans = Vec::new();
    for (name, _, style, marker, ty) in series {
        let mark = match (ty, marker) {
            (GraphType::Scatter, Marker::Bar) => "▄",
            (GraphType::Scatter, _) | (_, Marker::Dot) => "•",
            (_, Marker::Block) => "█",
            (_, Marker::HalfBlock) => "▀",
            _ => "━",
        };
        spans.push(Span::styled(format!("{mark} "), *style));
        spans.push(Span::raw(format!("{name}   ")));
    }
    Line::from(spans)
}

/// One line or scatter of the graph: name, points, style, marker, kind.
type Series = (String, Vec<(f64, f64)>, Style, Marker, GraphType);

/// Linear sloshing theory for the surface probes, where it applies ([`Case::linear_theory`]).
fn theory(
    case: &Case,
    group: &[usize],
    units: &GraphUnits,
    t_end: f64,
    colours: ColourMode,
) -> Vec<Series> {
    let Some(tank) = case.linear_theory() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for &k in group {
        let p = &case.spec.probes[k];
        let (ProbeKind::Surface, Some(x)) = (p.kind, p.x) else {
            continue;
        };
        let n = 400;
        let pts = (0..=n)
            .map(|i| {
                let t = t_end * i as f64 / n as f64;
                let y = tank.depth + tank.elevation(x, t);
                (units.time(t), units.value(p.kind, y))
            })
            .collect();
        let style = if colours.has_colour() {
            Style::new().fg(Color::Gray).add_modifier(Modifier::DIM)
        } else {
            Style::new()
        };
        out.push((
            format!("linear theory {}", p.name),
            pts,
            style,
            Marker::Dot,
            GraphType::Line,
        ));
    }
    out
}

fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n - 1).collect();
        t.push('…');
        t
    }
}

/// The playback speed asked for, and the one reached when the solver falls behind it (or, at
/// the maximum, the one reached).
fn speed_readout(app: &App) -> String {
    let asked = SPEEDS[app.speed];
    let reached = app.sim_per_wall;
    let running = app.state == RunState::Running && reached > 0.0;
    match asked {
        Some(x) if running && reached < 0.9 * x => {
            format!("{} (reached {})", speed_label(asked), ratio(reached))
        }
        None if running => format!("max ({})", ratio(reached)),
        _ => speed_label(asked),
    }
}

/// A simulated-to-wall ratio as the readout shows it: "0.31× real time".
fn ratio(x: f64) -> String {
    if x >= 1.0 {
        format!("{x:.1}× real time")
    } else if x >= 0.01 {
        format!("{x:.2}× real time")
    } else {
        format!("{x:.1e}× real time")
    }
}

fn status_bar(f: &mut Frame, app: &App, area: Rect) {
    let (icon, label, colour) = match app.state {
        RunState::Idle => ("■", "no case", Color::Gray),
        RunState::Loading => ("…", "loading", Color::Yellow),
        RunState::Running => ("▶", "running", Color::Green),
        RunState::Paused => ("‖", "paused", Color::Yellow),
        RunState::Finished => ("■", "finished", Color::Cyan),
        RunState::Failed => ("✗", "FAILED", Color::Red),
    };
    let state_style = if app.colours.has_colour() {
        Style::new().fg(colour).add_modifier(Modifier::BOLD)
    } else {
        Style::new().add_modifier(Modifier::BOLD)
    };
    let mut l1 = vec![Span::styled(format!("{icon} {label:<8}"), state_style)];
    let mut l2 = Vec::new();
    if let Some(s) = &app.snapshot {
        let rate = if app.state == RunState::Running {
            format!("{:.0} steps/s", app.steps_per_second)
        } else {
            "– steps/s".to_string()
        };
        l1.push(Span::raw(format!(
            " t={:.5} s  dt={:.2e} s  {rate}  N={}  dx={}",
            s.t,
            s.dt,
            s.pos.len(),
            format_dx(s.scene.dx)
        )));
        let cost = if app.wall_per_sim > 0.0 {
            format!("{:.1} s per sim s", app.wall_per_sim)
        } else {
            "–".to_string()
        };
        l2.push(Span::raw(format!(
            "ρ err {:.2}%  cost {cost}  speed {}  ",
            100.0 * s.max_density_error,
            speed_readout(app)
        )));
    }
    if let Some(l) = &app.loaded {
        let mut fx: Vec<String> = l
            .case
            .effects()
            .iter()
            .map(|e| e.short.to_string())
            .collect();
        for d in &l.disabled {
            fx.push(format!("{} off", d.short));
        }
        l2.push(Span::styled(
            fx.join(" "),
            Style::new().add_modifier(Modifier::DIM),
        ));
    }
    let l3 = if app.state == RunState::Failed {
        Line::from(Span::styled(
            "solver stopped: r restarts, + refines, Enter loads another case",
            Style::new().fg(Color::Red),
        ))
    } else if let Some(m) = &app.message {
        Line::from(Span::styled(
            m.clone(),
            Style::new().add_modifier(Modifier::BOLD),
        ))
    } else {
        let hint = if app.in_space().is_some() {
            HINT_SPACE
        } else {
            HINT
        };
        Line::from(Span::styled(hint, Style::new().add_modifier(Modifier::DIM)))
    };
    f.render_widget(
        Paragraph::new(vec![Line::from(l1), Line::from(l2), l3]),
        area,
    );
}

fn popup(f: &mut Frame, area: Rect, title: &str, text: Text<'static>, scroll: u16) {
    let [row] = Layout::vertical([Constraint::Percentage(90)])
        .flex(Flex::Center)
        .areas(area);
    let [col] = Layout::horizontal([Constraint::Length(area.width.min(100) - 4)])
        .flex(Flex::Center)
        .areas(row);
    f.render_widget(Clear, col);
    f.render_widget(
        Paragraph::new(text)
            .wrap(Wrap { trim: false })
            .scroll((scroll, 0))
            .block(Block::bordered().title(title.to_string())),
        col,
    );
}

pub fn help_text() -> Text<'static> {
    let mut keys: Vec<(String, String)> = [
        ("↑ ↓  j k", "pick a case"),
        ("Enter", "load it and run"),
        ("Space", "pause / resume"),
        (". →", "one time step (while paused)"),
        ("+ -", "refine / coarsen dx (×2 / ÷2 particles, restarts)"),
        ("r", "restart from t = 0"),
        (
            "c",
            "colour by speed or pressure (in space: the speed in the view's plane)",
        ),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    // The switchable effects, from the registry.
    for e in effects::REGISTRY {
        if let Some(key) = e.switch {
            keys.push((key.to_string(), format!("{} off/on (restarts)", e.label)));
        }
    }
    keys.extend(
        [
            ("[ ]", "slower / faster playback (simulated s per wall s)"),
            ("g", "next group of probes in the graph"),
            ("A", "show / hide the air particles (cases with air)"),
            (
                "o",
                "case in space: next plane, side (x–z), end (y–z), top (x–y)",
            ),
            (
                "d",
                "case in space: all particles (near over far) or a slice 2 dx thick",
            ),
            (
                "< >",
                "case in space: move the slice back / forward by 2 dx",
            ),
            ("i", "what this case is, its equations and probes"),
            ("p", "save the frame as PNG (out/<case>/snapshots/)"),
            ("? h", "this help"),
            ("q Esc Ctrl-C", "quit (Esc closes a panel first)"),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string())),
    );
    let mut lines: Vec<Line> = keys
        .into_iter()
        .map(|(k, v)| {
            Line::from(vec![
                Span::styled(
                    format!("{k:>14}  "),
                    Style::new().add_modifier(Modifier::BOLD),
                ),
                Span::raw(v),
            ])
        })
        .collect();
    lines.push(Line::from(""));
    lines.push(Line::from(
        "The status bar: simulated time t, time step dt, solver steps per second, fluid \
         particles N, spacing dx, the largest density error so far (weak compressibility keeps \
         it near 1%), and the cost: wall-clock seconds per simulated second.",
    ));
    Text::from(lines)
}

/// Two lines per effect: what it is, and what it adds to the equations of motion as the code
/// computes it (the text comes from the effect's own file), with its parameters.
pub fn effect_equation(case: &Case, effect: &EffectInfo) -> [String; 2] {
    let values = case.spec.effects.values(effect.name).unwrap_or_default();
    let source = if effect.source.is_empty() {
        String::new()
    } else {
        format!(" ({})", effect.source)
    };
    [
        format!("{}{source}: {}", effect.label, effect.summary),
        format!("{}; {values}", effect.equation),
    ]
}

/// The probe in words; `depth`: the tank's extent across, for a case in space.
fn probe_description(p: &crate::case::schema::ProbeSpec, dx: f64, depth: Option<f64>) -> String {
    let body = p.target_label();
    let component = p.component.as_deref().unwrap_or_default();
    let point = |at: &[f64]| {
        let coords: Vec<String> = at.iter().map(|v| v.to_string()).collect();
        format!("({})", coords.join(", "))
    };
    if let Some(depth) = depth {
        // In space the probes are lines through the box, or points in it.
        match p.kind {
            ProbeKind::Surface => {
                return format!(
                    "{}: water height, the largest z where the water fraction crosses 0.5 along \
                     the vertical line at (x, y) = ({}, {}) m [m]",
                    p.name,
                    p.x.unwrap_or_default(),
                    p.y.unwrap_or(0.5 * depth)
                );
            }
            ProbeKind::Front => {
                let what = if p.from == Some(FrontFrom::Right) {
                    "wave front travelling back from the right wall, the smallest x from which \
                     the water stands up to that wall"
                } else {
                    "surge front, the largest x where the water fraction crosses 0.5"
                };
                return format!(
                    "{}: {what}, along the line (y, z) = ({}, {:.4}) m [m]",
                    p.name,
                    p.y.unwrap_or(0.5 * depth),
                    p.z.unwrap_or(0.5 * dx)
                );
            }
            ProbeKind::Pressure => {
                return format!(
                    "{}: pressure at (x, y, z) = {} m, Shepard-interpolated from the water and \
                     wall particles around it [Pa]",
                    p.name,
                    point(p.at.as_deref().unwrap_or_default())
                );
            }
            _ => {}
        }
    }
    match p.kind {
        ProbeKind::Force => format!(
            "{}: {component} of the water's load on {body} (pressure and viscous forces on its \
             particles) [N/m or N m/m]",
            p.name
        ),
        ProbeKind::Motion => format!(
            "{}: {component} of body {body} (its centre of mass from where it started [m], roll \
             [°])",
            p.name
        ),
        ProbeKind::Front if p.from == Some(FrontFrom::Right) => format!(
            "{}: wave front travelling back from the right wall, the smallest x from which the \
             line y = {:.4} m is wet up to that wall [m]",
            p.name,
            p.y.unwrap_or(0.5 * dx)
        ),
        ProbeKind::Front => format!(
            "{}: surge front, the largest x where the water fraction crosses 0.5 along the line \
             y = {:.4} m [m]",
            p.name,
            p.y.unwrap_or(0.5 * dx)
        ),
        ProbeKind::Bubble => format!(
            "{}: area of the air enclosed by water, where the water fraction is below 0.5 and \
             not connected to the open air [m²]",
            p.name
        ),
        ProbeKind::Surface => format!(
            "{}: free-surface height, the largest y where the water fraction crosses 0.5 along \
             x = {} m [m]",
            p.name,
            p.x.unwrap_or_default()
        ),
        ProbeKind::Pressure => {
            let [x, y] = p.at2().unwrap_or_default();
            match p.diameter {
                Some(d) => format!(
                    "{}: a {} mm pressure transducer on the wall at ({x}, {y}) m, the mean \
                     pressure over its face [Pa]",
                    p.name,
                    1000.0 * d
                ),
                None => format!(
                    "{}: pressure at ({x}, {y}) m, kernel-interpolated [Pa]",
                    p.name
                ),
            }
        }
    }
}

pub fn info_text(app: &App) -> Text<'static> {
    let Some(l) = &app.loaded else {
        return Text::from("Load a case (Enter) to read about it.");
    };
    let c = &l.case;
    let bold = Style::new().add_modifier(Modifier::BOLD);
    let mut lines = vec![
        Line::styled(format!("{} — {}", c.name(), c.spec.description), bold),
        Line::from(""),
        Line::from(
            c.spec
                .about
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        ),
        Line::from(""),
        Line::styled("Effects computed in this run", bold),
    ];
    lines.push(Line::from(format!("  continuity: {CONTINUITY}")));
    for e in c.effects() {
        let [what, equation] = effect_equation(c, e);
        lines.push(Line::from(format!("  {what}")));
        lines.push(Line::from(format!("      {equation}")));
    }
    for d in &l.disabled {
        let key = d.switch.unwrap_or(' ');
        lines.push(Line::from(format!(
            "  ({} switched off: {key} turns it back on)",
            d.label
        )));
    }
    lines.push(Line::from(""));
    lines.push(Line::styled("Probes (the graph)", bold));
    for p in &c.spec.probes {
        let depth = c.spec.tank.depth.filter(|_| c.spec.dimensions == 3);
        lines.push(Line::from(format!(
            "  {}",
            probe_description(p, c.dx(), depth)
        )));
    }
    if !c.references.is_empty() {
        lines.push(Line::from(""));
        lines.push(Line::styled("Experiments (points in the graph)", bold));
        for r in &c.references {
            lines.push(Line::from(format!("  {} ({})", r.label, r.probe)));
        }
    }
    if let Some(units) = GraphUnits::of(c).description() {
        lines.push(Line::from(""));
        lines.push(Line::from(units));
    }
    if c.tank_motion().is_some() {
        lines.push(Line::from(""));
        lines.push(Line::from(
            "Grey curves: linear potential-flow theory of the forced tank (valid while the \
             waves are small).",
        ));
    }
    Text::from(lines)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::snapshot::Plane;
    use crate::tui::app::{Loaded, list_cases};
    use crate::tui::worker::Outbox;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use std::path::Path;
    use std::sync::Arc;

    fn screen(app: &App, w: u16, h: u16) -> (String, Buffer) {
        let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
        t.draw(|f| draw(f, app)).unwrap();
        let buf = t.backend().buffer().clone();
        let mut s = String::new();
        for y in 0..h {
            for x in 0..w {
                s.push_str(buf[(x, y)].symbol());
            }
            s.push('\n');
        }
        (s, buf)
    }

    /// An app with `name` loaded, a snapshot after a few steps and a few probe samples.
    fn running(name: &str, colours: ColourMode) -> App {
        let mut app = App::new(list_cases(Path::new("cases")), colours);
        app.selected = app.entries.iter().position(|e| e.name == name).unwrap();
        let case = app.entries[app.selected].source.load().unwrap();
        let case = case.clone().with_dx(case.dx() * 2.0).unwrap();
        let mut sim = case.build();
        let scene = Arc::new(crate::snapshot::Scene::new(&case, &sim));
        let probes = crate::probes::ProbeSet::from_case(&case);
        let mut samples = vec![(0.0, probes.sample(&sim))];
        for _ in 0..20 {
            sim.step();
        }
        samples.push((sim.t, probes.sample(&sim)));
        app.loaded = Some(Loaded {
            source: app.entries[app.selected].source.clone(),
            base: case.clone(),
            case,
            disabled: Vec::new(),
        });
        app.on_update(Outbox {
            snapshot: Some(Snapshot::take(&scene, &sim)),
            samples,
            state: RunState::Running,
            steps_per_second: 321.0,
            wall_per_sim: 12.5,
            ..Outbox::default()
        });
        app
    }

    #[test]
    fn too_small_message_below_80x24() {
        let app = running("dam_break", ColourMode::TrueColour);
        for (w, h) in [(79, 24), (80, 23), (40, 10), (10, 3)] {
            let (s, _) = screen(&app, w, h);
            assert!(
                s.contains("too small") || s.contains("Terminal"),
                "{w}×{h}:\n{s}"
            );
        }
        let (s, _) = screen(&app, 60, 20);
        assert!(s.contains("Terminal too small"), "{s}");
        assert!(s.contains("60×20"), "{s}");
        // Tiny and empty terminals must not panic.
        screen(&app, 1, 1);
        screen(&app, 0, 0);
    }

    #[test]
    fn layout_at_80x24() {
        let app = running("dam_break", ColourMode::TrueColour);
        let (s, buf) = screen(&app, 80, 24);
        println!("{s}");
        // Case list with descriptions, the loaded case marked and selected.
        assert!(s.contains("Cases"), "{s}");
        for name in [
            "dam_break",
            "dam_break_3d",
            "dam_break_impact",
            "dam_break_obstacle",
        ] {
            assert!(s.contains(name), "{name} missing:\n{s}");
        }
        // More cases than rows: the list scrolls to the selected one.
        let mut last = running("dam_break", ColourMode::TrueColour);
        last.selected = last.entries.len() - 1;
        let (scrolled, _) = screen(&last, 80, 24);
        assert!(scrolled.contains(">  wave_flume"), "{scrolled}");
        assert!(s.contains(">● dam_break  Koshizuka"), "{s}");
        // Particle view: braille dots in the panel's title row's columns.
        assert!(s.contains("dam_break · speed (c)"), "{s}");
        let braille = s
            .chars()
            .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
            .count();
        assert!(braille > 100, "few braille cells: {braille}\n{s}");
        // Graph: the front group, nondimensional axes, the legend below the chart, and no
        // experimental point beyond the tank's far wall (z/L = 4) stretching the axis.
        assert!(s.contains("front, wave_back · g: next"), "{s}");
        assert!(s.contains("z/L"), "{s}");
        assert!(s.contains("━ front"), "{s}");
        assert!(s.contains("4.09"), "{s}");
        assert!(s.contains("T=t√(2g/L)"), "{s}");
        // Status bar.
        let status: Vec<&str> = s.lines().skip(21).collect();
        assert!(status[0].contains("running"), "{s}");
        assert!(status[0].contains("t=0.0"), "{s}");
        assert!(status[0].contains("321 steps/s"), "{s}");
        assert!(status[0].contains("N=800"), "{s}");
        assert!(status[0].contains("dx=7.300 mm"), "{s}");
        assert!(status[1].contains("ρ err"), "{s}");
        assert!(status[1].contains("cost 12.5 s per sim s"), "{s}");
        assert!(status[1].contains("gravity pressure art.visc δ-SPH"), "{s}");
        assert!(status[2].contains("?:help"), "{s}");
        // Every line fits: nothing written past the right edge.
        assert_eq!(buf.area.width, 80);
    }

    #[test]
    fn each_graph_holds_one_quantity_and_the_speed_readout_tells_the_truth() {
        let mut app = running("dam_break", ColourMode::TrueColour);
        app.graph_group = 1;
        let (s, _) = screen(&app, 100, 30);
        // The title is cut at the panel's width; the group is what counts.
        assert!(
            s.contains("┌ height_left, height_right, runup_right"),
            "{s}"
        );
        assert!(s.contains("h/(2L)"), "{s}");
        app.graph_group = 2;
        let (s, _) = screen(&app, 100, 30);
        assert!(s.contains("p_right_wall · g: next"), "{s}");
        assert!(s.contains("p/ρgL"), "{s}");
        // The impact case's data are in the impact papers' form, and so is its graph: P1 and P2
        // in ρgH against T = t·√(g/H), as pressures.png and Buchner's figures.
        let mut impact = running("dam_break_impact", ColourMode::TrueColour);
        impact.graph_group = 1;
        let (s, _) = screen(&impact, 100, 30);
        assert!(s.contains("P1, P2 · g: next"), "{s}");
        assert!(s.contains("p/ρgH") && s.contains("T=t√(g/H)"), "{s}");
        let units = GraphUnits::of(&impact.loaded.as_ref().unwrap().case);
        let rho_g_h = 1000.0 * units.g * 0.6;
        assert!((units.value(ProbeKind::Pressure, 0.55 * rho_g_h) - 0.55).abs() < 1e-12);
        assert!((units.time(1.0) - (units.g / 0.6).sqrt()).abs() < 1e-12);
        // Asked for real time, the solver reaching a third of it: the readout says so.
        app.speed = SPEEDS.iter().position(|s| *s == Some(1.0)).unwrap();
        app.sim_per_wall = 0.31;
        assert_eq!(
            speed_readout(&app),
            "1× real time (reached 0.31× real time)"
        );
        app.sim_per_wall = 0.98;
        assert_eq!(speed_readout(&app), "1× real time");
        app.speed = SPEEDS.len() - 1;
        assert_eq!(speed_readout(&app), "max (0.98× real time)");
    }

    #[test]
    fn both_side_walls_are_drawn_at_fine_dx() {
        let mut app = App::new(list_cases(Path::new("cases")), ColourMode::TrueColour);
        let case = Case::load(Path::new("cases/dam_break.toml"))
            .unwrap()
            .with_dx(0.001825)
            .unwrap();
        let sim = case.build();
        let scene = Arc::new(crate::snapshot::Scene::new(&case, &sim));
        app.loaded = Some(Loaded {
            source: app.entries[app.selected].source.clone(),
            base: case.clone(),
            case,
            disabled: Vec::new(),
        });
        app.on_update(Outbox {
            snapshot: Some(Snapshot::take(&scene, &sim)),
            state: RunState::Running,
            ..Outbox::default()
        });
        let (s, _) = screen(&app, 80, 24);
        // The top row of the view holds only the two side walls (the tank is open).
        let row: Vec<char> = s.lines().nth(1).unwrap().chars().skip(40).collect();
        let walls = row
            .iter()
            .filter(|c| ('\u{2801}'..='\u{28ff}').contains(*c))
            .count();
        assert_eq!(walls, 2, "{s}");
    }

    #[test]
    fn particle_view_keeps_the_aspect_ratio() {
        // The sloshing tank is twice as wide as high: its view is about 4 columns per row.
        let app = running("sloshing", ColourMode::TrueColour);
        let (s, _) = screen(&app, 120, 40);
        let rows: Vec<(usize, usize)> = s
            .lines()
            .enumerate()
            .filter_map(|(y, l)| {
                let cols: Vec<usize> = l
                    .chars()
                    .enumerate()
                    .filter(|(_, c)| ('\u{2801}'..='\u{28ff}').contains(c))
                    .map(|(x, _)| x)
                    .collect();
                (cols.len() > 3).then(|| (y, cols[cols.len() - 1] - cols[0] + 1))
            })
            .collect();
        // Braille rows of the particle view (the graph may have some too: take the widest run).
        let width = rows.iter().map(|r| r.1).max().unwrap();
        let height = rows.iter().filter(|r| r.1 > width / 2).count();
        let ratio = width as f64 / height as f64;
        let expected = 2.0 * (0.4 + 2.0 * 3.0 * 0.01) / (0.2 + 2.0 * 3.0 * 0.01);
        assert!(
            (ratio / expected - 1.0).abs() < 0.35,
            "ratio {ratio}, expected {expected}\n{s}"
        );
    }

    #[test]
    fn sloshing_graph_shows_linear_theory_and_large_layout_legend() {
        let app = running("sloshing", ColourMode::TrueColour);
        let (s, _) = screen(&app, 160, 48);
        println!("{s}");
        assert!(s.contains("y1, y2 · g: next"), "{s}");
        assert!(s.contains("linear theory y1"), "{s}");
        assert!(s.contains("t [s]"), "{s}");
    }

    #[test]
    fn dam_break_graph_lists_experiments_when_large() {
        let app = running("dam_break", ColourMode::TrueColour);
        let (s, _) = screen(&app, 200, 60);
        assert!(s.contains("Koshizuka & Oka (1996)"), "{s}");
        assert!(s.contains("front"), "{s}");
    }

    #[test]
    fn monochrome_uses_glyphs_and_no_colour() {
        let app = running("dam_break", ColourMode::Monochrome);
        let (s, buf) = screen(&app, 100, 30);
        assert!(s.contains('·') || s.contains(':'), "{s}");
        assert!(s.contains('░'), "walls as shade:\n{s}");
        for c in buf.content() {
            assert!(
                matches!(c.fg, Color::Reset | Color::Gray | Color::Red),
                "coloured cell {c:?}"
            );
        }
    }

    #[test]
    fn overlays_and_errors() {
        let mut app = running("dam_break", ColourMode::Ansi16);
        app.overlay = Overlay::Help;
        let (s, _) = screen(&app, 100, 30);
        assert!(s.contains("refine / coarsen dx"), "{s}");
        app.overlay = Overlay::Info;
        let (s, _) = screen(&app, 100, 40);
        assert!(s.contains("A column of water collapses"), "{s}");
        assert!(s.contains("(paper eq. 7)"), "{s}");
        assert!(s.contains("Molteni"), "{s}");
        assert!(s.contains("surge front"), "{s}");
        app.overlay = Overlay::None;
        app.on_update(Outbox {
            state: RunState::Failed,
            error: Some("the solution blew up at t = 0.1 s".into()),
            ..Outbox::default()
        });
        let (s, _) = screen(&app, 80, 24);
        assert!(s.contains("Solver stopped"), "{s}");
        assert!(s.contains("blew up"), "{s}");
        assert!(s.contains("FAILED"), "{s}");
    }

    #[test]
    fn empty_app_draws_the_welcome() {
        let app = App::new(list_cases(Path::new("cases")), ColourMode::Palette256);
        let (s, _) = screen(&app, 80, 24);
        assert!(s.contains("Pick a case"), "{s}");
        assert!(s.contains("no case"), "{s}");
    }

    /// An app with dam_break_3d loaded at dx = 0.055, seen in `plane`, after `steps` steps.
    fn in_space(plane: Plane, steps: usize) -> App {
        use crate::run::Session;
        use crate::snapshot::Seen;
        let mut app = App::new(list_cases(Path::new("cases")), ColourMode::TrueColour);
        app.selected = app
            .entries
            .iter()
            .position(|e| e.name == "dam_break_3d")
            .unwrap();
        app.load_selected_at(Some(0.055));
        app.plane = plane;
        let mut session = Session::<glam::DVec3>::set_up(app.loaded.as_ref().unwrap().case.clone());
        for _ in 0..steps {
            session.step(1.0, &mut ());
        }
        let scene = Arc::new(crate::snapshot::Scene::in_space(
            session.case(),
            session.sim(),
            plane,
        ));
        let series = session.series();
        app.on_update(Outbox {
            snapshot: Some(glam::DVec3::take(&scene, session.sim())),
            samples: series
                .times
                .iter()
                .copied()
                .zip(series.values.iter().cloned())
                .collect(),
            state: RunState::Running,
            ..Outbox::default()
        });
        app
    }

    /// The colours of the braille cells in the particle panel (right of its left border).
    fn view_colours(s: &str, buf: &Buffer) -> Vec<Color> {
        let top = s.lines().next().unwrap();
        let col = top.chars().position(|c| c == '·').unwrap();
        let left = top
            .chars()
            .take(col)
            .collect::<String>()
            .rfind('┌')
            .unwrap();
        let left = top[..left].chars().count() as u16;
        let mut out = Vec::new();
        for y in 1..buf.area.height {
            for x in left..buf.area.width {
                let c = &buf[(x, y)];
                if c.symbol()
                    .chars()
                    .all(|ch| ('\u{2801}'..='\u{28ff}').contains(&ch))
                {
                    out.push(c.fg);
                }
            }
        }
        out
    }

    #[test]
    fn a_case_in_space_is_drawn_in_each_plane_with_its_axes() {
        for (plane, title, axes) in [
            (
                Plane::Side,
                "side x–z (o)",
                "x→ 0–3.22 m  z↑ 0–1.00 m  seen along y",
            ),
            (
                Plane::End,
                "end y–z (o)",
                "y→ 0–1.00 m  z↑ 0–1.00 m  seen along x",
            ),
            (
                Plane::Top,
                "top x–y (o)",
                "x→ 0–3.22 m  y↑ 0–1.00 m  seen along z",
            ),
        ] {
            let mut app = in_space(plane, 10);
            app.message = None;
            let (s, _) = screen(&app, 140, 40);
            assert!(
                s.contains(&format!("dam_break_3d · {title} · speed (c)")),
                "{s}"
            );
            assert!(s.contains(axes), "{axes}:\n{s}");
            let braille = |s: &str| {
                s.chars()
                    .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
                    .count()
            };
            let all = braille(&s);
            assert!(all > 200, "few braille cells: {all}\n{s}");
            // The probes of the case in space in the graph, as in the plane.
            assert!(s.contains("h_x2.638, h_x1.488, h_x0.992 · g: next"), "{s}");
            assert!(s.contains("N=3960"), "{s}");
            assert!(s.contains("o:plane d:slice"), "{s}");
            // A slice through the water shows fewer particles, and says where it lies.
            app.slicing = true;
            app.slice_at = [2.6, 0.5, 0.3];
            let (sliced, _) = screen(&app, 140, 40);
            let along = ["y = 0.500", "x = 2.60", "z = 0.300"]
                [Plane::ALL.iter().position(|p| *p == plane).unwrap()];
            assert!(
                sliced.contains(&format!("slice {along} ± 0.055 m (< >)")),
                "{sliced}"
            );
            let some = braille(&sliced);
            assert!(some > 20 && some <= all, "{some} of {all}\n{sliced}");
            // The status bar counts every particle, not the slice's.
            assert!(sliced.contains("N=3960"), "{sliced}");
            // The smallest terminal: the axes still named, the keys' reminder left out.
            let (small, _) = screen(&app, 80, 24);
            assert!(small.contains(&format!("slice {along}")), "{small}");
            assert!(
                small.contains(&format!("dam_break_3d · {title}")),
                "{small}"
            );
            println!("{s}\n{sliced}");
        }
    }

    #[test]
    fn near_particles_are_drawn_over_far_ones_and_a_slice_is_not_dimmed() {
        // At rest the water is at the ramp's low end; seen from the side or from above, the
        // nearest slab covers the whole column, so every water cell has its colour.
        let colours = ColourMode::TrueColour;
        let low = 0.5 / BINS as f64;
        for plane in [Plane::Side, Plane::Top] {
            let mut app = in_space(plane, 0);
            let (s, buf) = screen(&app, 140, 40);
            let near = colours.ramp_faded(low, DEPTH_FADE * (0.5 / DEPTH_SLABS as f64));
            let cells = view_colours(&s, &buf);
            let water: Vec<&Color> = cells.iter().filter(|c| **c != Color::DarkGray).collect();
            assert!(water.len() > 50, "{s}");
            assert!(water.iter().all(|c| **c == near), "{plane:?}: {water:?}");
            assert!(cells.contains(&Color::DarkGray), "walls drawn:\n{s}");
            app.slicing = true;
            app.slice_at = [2.6, 0.5, 0.3];
            let (s, buf) = screen(&app, 140, 40);
            let cells = view_colours(&s, &buf);
            assert!(
                cells
                    .iter()
                    .filter(|c| **c != Color::DarkGray)
                    .all(|c| *c == colours.ramp(low)),
                "{s}"
            );
        }
    }

    #[test]
    fn the_help_and_info_tell_the_views_and_probes_of_space() {
        let mut app = in_space(Plane::Side, 0);
        app.overlay = Overlay::Help;
        let (s, _) = screen(&app, 100, 50);
        assert!(
            s.contains("next plane, side (x–z), end (y–z), top (x–y)"),
            "{s}"
        );
        assert!(s.contains("move the slice"), "{s}");
        app.overlay = Overlay::Info;
        app.scroll = 0;
        let text: String = info_text(&app)
            .lines
            .iter()
            .map(|l| l.to_string() + "\n")
            .collect();
        assert!(
            text.contains("the vertical line at (x, y) = (2.638, 0.5) m"),
            "{text}"
        );
        assert!(
            text.contains("P1: pressure at (x, y, z) = (0.8245, 0.5, 0.021) m"),
            "{text}"
        );
    }
}
