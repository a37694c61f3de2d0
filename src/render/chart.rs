//! Line-and-marker charts of time series: simulated series as lines, experimental points as
//! markers, axes with ticks and labels, and a legend where it hides the least data. Either
//! axis can be logarithmic (for cost against error), and points can carry text labels.

use super::font::{Anchor, TextStyle, draw_text, draw_text_vertical, text_width};
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

/// Okabe & Ito's colour-blind-safe palette (black omitted: it is the axes' colour).
pub const PALETTE: [[u8; 3]; 7] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [120, 120, 120],
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    Line,
    DashedLine,
    Circle,
    Square,
    Triangle,
    Diamond,
}

impl Mark {
    /// Marker shapes in the order datasets get them.
    pub const MARKERS: [Mark; 4] = [Mark::Circle, Mark::Square, Mark::Triangle, Mark::Diamond];

    fn is_line(self) -> bool {
        matches!(self, Mark::Line | Mark::DashedLine)
    }
}

#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    pub color: [u8; 3],
}

#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Logarithmic x axis (values ≤ 0 are not drawn).
    pub x_log: bool,
    /// Logarithmic y axis (values ≤ 0 are not drawn).
    pub y_log: bool,
    /// Text placed beside data points, e.g. which run a point is.
    pub labels: Vec<PointLabel>,
}

/// A text beside the point (x, y), on its right unless that would leave the plot.
#[derive(Clone, Debug)]
pub struct PointLabel {
    pub x: f64,
    pub y: f64,
    pub text: String,
}

const INK: [u8; 3] = [0, 0, 0];
const GRID: [u8; 3] = [225, 225, 225];
const LEFT: f32 = 86.0;
const RIGHT: f32 = 24.0;
const TOP: f32 = 44.0;
const BOTTOM: f32 = 64.0;

/// Ticks at 1, 2 or 5 × 10^k inside [lo, hi], about `target` of them, and their step.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    if !(hi > lo && lo.is_finite() && hi.is_finite()) {
        return (vec![lo], 1.0);
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks = (first..=last).map(|k| k as f64 * step).collect();
    (ticks, step)
}

/// Ticks of a logarithmic axis over [lo, hi] (both > 0): the powers of ten, or 1-2-5 or every
/// integer mantissa when the range spans too few decades for at least three ticks.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return vec![lo];
    }
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |mantissas: &[f64]| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|&v| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9))
            .collect()
    };
    for mantissas in [
        &[1.0][..],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ] {
        let ticks = inside(mantissas);
        if ticks.len() >= 3 {
            return ticks;
        }
    }
    inside(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
}

/// A logarithmic axis over the data's [lo, hi] (both > 0) that begins and ends on a tick, so
/// that its ticks span it: the range widened to the 1, 2, 5 × 10^k just outside it; to the
/// powers of ten where that would make more than 12 ticks; to the integer mantissas where 1-2-5
/// makes fewer than four (a range within a factor of about 3, which 1-2-5 would widen too
/// much). Returns the widened range and its ticks; None for a range too narrow for three ticks
/// of any of these (less than a factor of about 1.5).
pub fn log_axis(lo: f64, hi: f64) -> Option<(f64, f64, Vec<f64>)> {
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return None;
    }
    let (k0, k1) = (lo.log10().floor() as i32 - 1, hi.log10().ceil() as i32 + 1);
    let span = |mantissas: &[f64]| -> (f64, f64, Vec<f64>) {
        let values: Vec<f64> = (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .collect();
        let a = values
            .iter()
            .copied()
            .filter(|&v| v <= lo * (1.0 + 1e-9))
            .fold(values[0], f64::max);
        let b = values
            .iter()
            .copied()
            .filter(|&v| v >= hi * (1.0 - 1e-9))
            .fold(values[values.len() - 1], f64::min);
        let ticks = values.into_iter().filter(|&v| v >= a && v <= b).collect();
        (a, b, ticks)
    };
    let one_two_five = span(&[1.0, 2.0, 5.0]);
    let chosen = match one_two_five.2.len() {
        4..=12 => one_two_five,
        n if n > 12 => span(&[1.0]),
        _ => span(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]),
    };
    (chosen.2.len() >= 3).then_some(chosen)
}

/// A logarithmic axis' tick label: plain decimals from 0.001 to 99999, else like 2e-5.
pub fn format_log_tick(v: f64) -> String {
    let k = v.log10().floor() as i32;
    if (-3..5).contains(&k) {
        format!("{v:.*}", (-k).max(0) as usize)
    } else {
        let m = v / 10f64.powi(k);
        format!("{}e{k}", format_tick(m, 1.0))
    }
}

/// A tick label with as many decimals as the step needs.
pub fn format_tick(v: f64, step: f64) -> String {
    let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    // Avoid "-0.0".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// One axis of a chart: its range in axis coordinates (log10 of the values on a log axis) and,
/// for a log axis that [`log_axis`] could widen, its ticks (values).
struct Range {
    lo: f64,
    hi: f64,
    ticks: Option<Vec<f64>>,
}

/// An axis over the data's range [lo, hi] in axis coordinates: a log axis widened to begin and
/// end on a tick ([`log_axis`]) and padded by 3 %, any other padded by 4 % (never empty).
fn range(lo: f64, hi: f64, log: bool) -> Range {
    if log && let Some((a, b, ticks)) = log_axis(10f64.powf(lo), 10f64.powf(hi)) {
        let (a, b) = (a.log10(), b.log10());
        let d = 0.03 * (b - a);
        return Range {
            lo: a - d,
            hi: b + d,
            ticks: Some(ticks),
        };
    }
    let d = if hi > lo {
        0.04 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    Range {
        lo: lo - d,
        hi: hi + d,
        ticks: None,
    }
}

/// The x and y axes over all series' data.
fn bounds(chart: &Chart) -> (Range, Range) {
    let pts = chart.series.iter().flat_map(|s| &s.points);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in pts.filter_map(|&(x, y)| to_axes(chart.x_log, chart.y_log, x, y)) {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0 > x1 {
        let unit = || Range {
            lo: 0.0,
            hi: 1.0,
            ticks: None,
        };
        return (unit(), unit());
    }
    (range(x0, x1, chart.x_log), range(y0, y1, chart.y_log))
}

/// A data point in axis coordinates: log10 on a logarithmic axis; None if it cannot be drawn
/// (not finite, or ≤ 0 on a log axis).
fn to_axes(x_log: bool, y_log: bool, x: f64, y: f64) -> Option<(f64, f64)> {
    let t = |v: f64, log: bool| match log {
        true => (v > 0.0).then(|| v.log10()),
        false => Some(v),
    };
    let (x, y) = (t(x, x_log)?, t(y, y_log)?);
    (x.is_finite() && y.is_finite()).then_some((x, y))
}

/// Maps data to pixels inside the plot area; the bounds are in axis coordinates.
struct Axes {
    l: f32,
    t: f32,
    r: f32,
    b: f32,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    x_log: bool,
    y_log: bool,
}

impl Axes {
    /// Pixel of a point in axis coordinates.
    fn px(&self, x: f64, y: f64) -> (f32, f32) {
        (
            self.l + ((x - self.x0) / (self.x1 - self.x0)) as f32 * (self.r - self.l),
            self.b - ((y - self.y0) / (self.y1 - self.y0)) as f32 * (self.b - self.t),
        )
    }

    /// Pixel of a data point, None if it cannot be drawn.
    fn map(&self, x: f64, y: f64) -> Option<(f32, f32)> {
        let (x, y) = to_axes(self.x_log, self.y_log, x, y)?;
        Some(self.px(x, y))
    }

    /// Ticks along one axis: (position in axis coordinates, label).
    fn ticks(range: &Range, log: bool, target: usize) -> Vec<(f64, String)> {
        let (lo, hi) = (range.lo, range.hi);
        if let Some(ticks) = &range.ticks {
            return ticks
                .iter()
                .map(|&v| (v.log10(), format_log_tick(v)))
                .collect();
        }
        if log {
            let (lo, hi) = (10f64.powf(lo), 10f64.powf(hi));
            let ticks = log_ticks(lo, hi);
            if ticks.len() >= 3 {
                return ticks
                    .into_iter()
                    .map(|v| (v.log10(), format_log_tick(v)))
                    .collect();
            }
            // Less than a factor of three: round values as on a linear axis.
            let (ticks, step) = nice_ticks(lo, hi, 6);
            ticks
                .into_iter()
                .filter(|&v| v > 0.0)
                .map(|v| (v.log10(), format_tick(v, step)))
                .collect()
        } else {
            let (ticks, step) = nice_ticks(lo, hi, target);
            ticks
                .into_iter()
                .map(|v| (v, format_tick(v, step)))
                .collect()
        }
    }
}

fn paint(c: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c[0], c[1], c[2], 255);
    p
}

fn hline(pixmap: &mut Pixmap, x0: f32, x1: f32, y: f32, c: [u8; 3]) {
    if let Some(r) = Rect::from_ltrb(x0, y.round() - 0.5, x1, y.round() + 0.5) {
        pixmap.fill_rect(r, &paint(c), Transform::identity(), None);
    }
}

fn vline(pixmap: &mut Pixmap, x: f32, y0: f32, y1: f32, c: [u8; 3]) {
    if let Some(r) = Rect::from_ltrb(x.round() - 0.5, y0, x.round() + 0.5, y1) {
        pixmap.fill_rect(r, &paint(c), Transform::identity(), None);
    }
}

/// The plot area of a `width` × `height` chart and its two axes.
fn layout(chart: &Chart, width: u32, height: u32) -> (Axes, Range, Range) {
    let (xr, yr) = bounds(chart);
    let ax = Axes {
        l: LEFT,
        t: TOP,
        r: width as f32 - RIGHT,
        b: height as f32 - BOTTOM,
        x0: xr.lo,
        x1: xr.hi,
        y0: yr.lo,
        y1: yr.hi,
        x_log: chart.x_log,
        y_log: chart.y_log,
    };
    (ax, xr, yr)
}

/// Draws the chart into a new `width` × `height` image.
pub fn draw(chart: &Chart, width: u32, height: u32) -> Pixmap {
    let mut pixmap = Pixmap::new(width, height).expect("non-zero chart size");
    pixmap.fill(Color::WHITE);
    let (ax, xr, yr) = layout(chart, width, height);
    let (x0, y0) = (ax.x0, ax.y0);
    for (x, label) in Axes::ticks(&xr, chart.x_log, 8) {
        let (px, _) = ax.px(x, y0);
        vline(&mut pixmap, px, ax.t, ax.b, GRID);
        vline(&mut pixmap, px, ax.b, ax.b + 5.0, INK);
        draw_text(
            &mut pixmap,
            &label,
            px,
            ax.b + 8.0,
            Anchor::TopCenter,
            TextStyle::Small,
            INK,
        );
    }
    for (y, label) in Axes::ticks(&yr, chart.y_log, 7) {
        let (_, py) = ax.px(x0, y);
        hline(&mut pixmap, ax.l, ax.r, py, GRID);
        hline(&mut pixmap, ax.l - 5.0, ax.l, py, INK);
        draw_text(
            &mut pixmap,
            &label,
            ax.l - 8.0,
            py,
            Anchor::MiddleRight,
            TextStyle::Small,
            INK,
        );
    }
    // Frame of the plot area.
    hline(&mut pixmap, ax.l, ax.r, ax.b, INK);
    hline(&mut pixmap, ax.l, ax.r, ax.t, INK);
    vline(&mut pixmap, ax.l, ax.t, ax.b, INK);
    vline(&mut pixmap, ax.r, ax.t, ax.b, INK);
    let cx = 0.5 * (ax.l + ax.r);
    draw_text(
        &mut pixmap,
        &chart.title,
        cx,
        10.0,
        Anchor::TopCenter,
        TextStyle::Title,
        INK,
    );
    let xl_y = ax.b + 32.0;
    draw_text(
        &mut pixmap,
        &chart.x_label,
        cx,
        xl_y,
        Anchor::TopCenter,
        TextStyle::Normal,
        INK,
    );
    let yl_x = 16.0;
    draw_text_vertical(
        &mut pixmap,
        &chart.y_label,
        yl_x,
        0.5 * (ax.t + ax.b),
        TextStyle::Normal,
        INK,
    );
    // Lines first, markers over them.
    for s in chart.series.iter().filter(|s| s.mark.is_line()) {
        draw_line(&mut pixmap, &ax, s);
    }
    for s in chart.series.iter().filter(|s| !s.mark.is_line()) {
        for (px, py) in s.points.iter().filter_map(|&(x, y)| ax.map(x, y)) {
            marker(&mut pixmap, s.mark, px, py, s.color);
        }
    }
    let labels = label_boxes(&ax, chart);
    for (text, (l, t)) in &labels {
        draw_text(
            &mut pixmap,
            text,
            *l,
            *t,
            Anchor::TopLeft,
            TextStyle::Small,
            INK,
        );
    }
    legend(&mut pixmap, &ax, chart, &labels);
    pixmap
}

/// Where each point label goes (its top-left corner): beside its point, right or left of it
/// (level with it or up to two lines above or below) or centred above or below it, moved
/// inside the plot; of these the one that overlaps the labels already placed least, then
/// covers the fewest markers, then sits nearest its point, in that order of importance (a tie
/// goes to the first: right of the point, level with it).
fn label_boxes(ax: &Axes, chart: &Chart) -> Vec<(String, (f32, f32))> {
    let h = TextStyle::Small.height() as f32;
    let markers: Vec<(f32, f32)> = chart
        .series
        .iter()
        .filter(|s| !s.mark.is_line())
        .flat_map(|s| s.points.iter().filter_map(|&(x, y)| ax.map(x, y)))
        .collect();
    let mut placed: Vec<(String, (f32, f32))> = Vec::new();
    let mut sizes: Vec<f32> = Vec::new();
    for lab in &chart.labels {
        let Some((px, py)) = ax.map(lab.x, lab.y) else {
            continue;
        };
        let w = text_width(&lab.text, TextStyle::Small) as f32;
        let inside = |(l, t): (f32, f32)| {
            (
                l.clamp(ax.l + 2.0, (ax.r - 2.0 - w).max(ax.l + 2.0)),
                t.clamp(ax.t + 2.0, (ax.b - h - 2.0).max(ax.t + 2.0)),
            )
        };
        let mut candidates = Vec::new();
        for dy in [0.0, -0.6, 0.6, -1.1, 1.1, -1.7, 1.7, -2.2, 2.2] {
            for left in [px + 10.0, px - 10.0 - w] {
                candidates.push(inside((left, py - h / 2.0 + dy * h)));
            }
        }
        for top in [py - 10.0 - h, py + 10.0] {
            candidates.push(inside((px - w / 2.0, top)));
        }
        let overlap = |(l, t): (f32, f32), (l2, t2): (f32, f32), w2: f32| {
            let x = (l + w).min(l2 + w2) - l.max(l2);
            let y = (t + h).min(t2 + h) - t.max(t2);
            x.max(0.0) * y.max(0.0)
        };
        let score = |&(l, t): &(f32, f32)| {
            let clash: f32 = placed
                .iter()
                .zip(&sizes)
                .map(|((_, b), &w2)| overlap((l, t), *b, w2))
                .sum();
            let covered = markers
                .iter()
                .filter(|m| {
                    m.0 >= l - 5.0 && m.0 <= l + w + 5.0 && m.1 >= t - 5.0 && m.1 <= t + h + 5.0
                })
                .count() as f32;
            100.0 * clash + 30.0 * covered + box_distance((l, t, w, h), (px, py))
        };
        let best = candidates
            .iter()
            .min_by(|a, b| score(a).total_cmp(&score(b)))
            .copied()
            .expect("candidates");
        placed.push((lab.text.clone(), best));
        sizes.push(w);
    }
    placed
}

/// How far the point p lies from the box (left, top, width, height), in pixels (0 inside).
fn box_distance((l, t, w, h): (f32, f32, f32, f32), (px, py): (f32, f32)) -> f32 {
    let dx = (l - px).max(px - (l + w)).max(0.0);
    let dy = (t - py).max(py - (t + h)).max(0.0);
    dx.hypot(dy)
}

/// A polyline through the series; a non-finite value (a probe that found no water) breaks it.
fn draw_line(pixmap: &mut Pixmap, ax: &Axes, s: &Series) {
    let mut pb = PathBuilder::new();
    let mut pen_down = false;
    for &(x, y) in &s.points {
        let Some((px, py)) = ax.map(x, y) else {
            pen_down = false;
            continue;
        };
        if pen_down {
            pb.line_to(px, py);
        } else {
            pb.move_to(px, py);
            pen_down = true;
        }
    }
    let Some(path) = pb.finish() else { return };
    let stroke = Stroke {
        width: 2.0,
        dash: (s.mark == Mark::DashedLine)
            .then(|| StrokeDash::new(vec![9.0, 6.0], 0.0))
            .flatten(),
        ..Stroke::default()
    };
    pixmap.stroke_path(&path, &paint(s.color), &stroke, Transform::identity(), None);
}

fn marker(pixmap: &mut Pixmap, mark: Mark, x: f32, y: f32, c: [u8; 3]) {
    let r = 4.5;
    let mut pb = PathBuilder::new();
    match mark {
        Mark::Circle => pb.push_circle(x, y, r),
        Mark::Square => {
            let r = r * 0.85;
            pb.push_rect(Rect::from_ltrb(x - r, y - r, x + r, y + r).expect("square"));
        }
        Mark::Triangle => {
            pb.move_to(x, y - 1.2 * r);
            pb.line_to(x + 1.05 * r, y + 0.8 * r);
            pb.line_to(x - 1.05 * r, y + 0.8 * r);
            pb.close();
        }
        Mark::Diamond => {
            pb.move_to(x, y - 1.25 * r);
            pb.line_to(x + r, y);
            pb.line_to(x, y + 1.25 * r);
            pb.line_to(x - r, y);
            pb.close();
        }
        Mark::Line | Mark::DashedLine => {
            pb.move_to(x - 12.0, y);
            pb.line_to(x + 12.0, y);
        }
    }
    let Some(path) = pb.finish() else { return };
    if mark.is_line() {
        let stroke = Stroke {
            width: 2.0,
            dash: (mark == Mark::DashedLine)
                .then(|| StrokeDash::new(vec![6.0, 4.0], 0.0))
                .flatten(),
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
    } else {
        pixmap.fill_path(
            &path,
            &paint(c),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
        let edge = Stroke {
            width: 1.0,
            ..Stroke::default()
        };
        pixmap.stroke_path(
            &path,
            &paint([40, 40, 40]),
            &edge,
            Transform::identity(),
            None,
        );
    }
}

/// Where a legend box of `w` × `h` goes: the place inside the plot that covers the fewest of
/// `pts` (pixels of data and labels). The corners first (a tie goes to them), then the middles of
/// the edges and the centre, for charts whose data fill every corner (a study's cost–accuracy
/// points often do).
fn legend_place(ax: &Axes, w: f32, h: f32, pts: &[(f32, f32)]) -> (f32, f32) {
    let pad = 8.0;
    let (mid_x, mid_y) = (0.5 * (ax.l + ax.r - w), 0.5 * (ax.t + ax.b - h));
    let places = [
        (ax.r - pad - w, ax.t + pad),
        (ax.l + pad, ax.t + pad),
        (ax.r - pad - w, ax.b - pad - h),
        (ax.l + pad, ax.b - pad - h),
        (ax.r - pad - w, mid_y),
        (ax.l + pad, mid_y),
        (mid_x, ax.t + pad),
        (mid_x, ax.b - pad - h),
        (mid_x, mid_y),
    ];
    let covered = |&(l, t): &(f32, f32)| {
        pts.iter()
            .filter(|p| {
                p.0 >= l - 4.0 && p.0 <= l + w + 4.0 && p.1 >= t - 4.0 && p.1 <= t + h + 4.0
            })
            .count()
    };
    *places
        .iter()
        .min_by_key(|p| covered(p))
        .expect("nine places")
}

/// The legend box where it covers the fewest data points and point labels ([`legend_place`]).
fn legend(pixmap: &mut Pixmap, ax: &Axes, chart: &Chart, labels: &[(String, (f32, f32))]) {
    if chart.series.is_empty() {
        return;
    }
    let row = 22.0;
    let w = chart
        .series
        .iter()
        .map(|s| text_width(&s.label, TextStyle::Small))
        .max()
        .unwrap_or(0) as f32
        + 48.0;
    let h = row * chart.series.len() as f32 + 10.0;
    // Points of lines sampled densely, so that a line crossing the box counts.
    let mut pts: Vec<(f32, f32)> = Vec::new();
    for s in &chart.series {
        for win in s.points.windows(2) {
            let (Some(a), Some(b)) = (ax.map(win[0].0, win[0].1), ax.map(win[1].0, win[1].1))
            else {
                continue;
            };
            let n = if s.mark.is_line() { 8 } else { 1 };
            for i in 0..n {
                let f = i as f32 / n as f32;
                pts.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
        if let Some(p) = s.points.last().and_then(|&(x, y)| ax.map(x, y)) {
            pts.push(p);
        }
    }
    // A label counts as a row of points along its box, heavier than one data point.
    let lh = TextStyle::Small.height() as f32;
    for (text, (l, t)) in labels {
        let w = text_width(text, TextStyle::Small) as f32;
        for i in 0..=8 {
            let x = l + w * i as f32 / 8.0;
            pts.extend([(x, *t), (x, t + lh / 2.0), (x, t + lh)]);
        }
    }
    let (l, t) = legend_place(ax, w, h, &pts);
    let bg = Rect::from_xywh(l, t, w, h).expect("legend box");
    let mut white = paint([255, 255, 255]);
    white.set_color(Color::from_rgba8(255, 255, 255, 235));
    pixmap.fill_rect(bg, &white, Transform::identity(), None);
    let edge = Stroke {
        width: 1.0,
        ..Stroke::default()
    };
    pixmap.stroke_path(
        &PathBuilder::from_rect(bg),
        &paint([150, 150, 150]),
        &edge,
        Transform::identity(),
        None,
    );
    for (k, s) in chart.series.iter().enumerate() {
        let y = t + 5.0 + row * (k as f32 + 0.5);
        marker(pixmap, s.mark, l + 20.0, y, s.color);
        draw_text(
            pixmap,
            &s.label,
            l + 40.0,
            y,
            Anchor::MiddleLeft,
            TextStyle::Small,
            INK,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let (t, s) = nice_ticks(0.0, 1.0, 5);
        assert_eq!(s, 0.2);
        assert_eq!(t.len(), 6);
        let (t, s) = nice_ticks(-0.013, 0.027, 6);
        assert!((s - 0.01).abs() < 1e-15, "{s}");
        assert!(t.iter().all(|&v| (-0.013..=0.027).contains(&v)));
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(-0.0, 0.5), "0.0");
        assert_eq!(format_tick(1500.0, 500.0), "1500");
    }

    #[test]
    fn log_ticks_cover_decades_or_mantissas() {
        assert_eq!(log_ticks(0.003, 20.0), [0.01, 0.1, 1.0, 10.0]);
        let t = log_ticks(0.03, 0.6);
        assert_eq!(t.len(), 4, "{t:?}");
        assert!((t[0] - 0.05).abs() < 1e-12 && (t[3] - 0.5).abs() < 1e-12);
        // Less than a factor of 3: every mantissa.
        assert_eq!(log_ticks(2.5, 6.5).len(), 4);
        assert_eq!(format_log_tick(0.05), "0.05");
        assert_eq!(format_log_tick(200.0), "200");
        assert_eq!(format_log_tick(2e-5), "2e-5");
    }

    #[test]
    fn log_axes_place_decades_evenly_and_labels_beside_points() {
        let chart = Chart {
            series: vec![Series {
                label: "power law".into(),
                points: vec![(1.0, 1.0), (10.0, 100.0), (100.0, 10000.0), (0.0, 5.0)],
                mark: Mark::Circle,
                color: PALETTE[0],
            }],
            x_log: true,
            y_log: true,
            labels: vec![PointLabel {
                x: 10.0,
                y: 100.0,
                text: "middle".into(),
            }],
            ..Chart::default()
        };
        let p = draw(&chart, 400, 300);
        // The decades are evenly spaced and the point at x = 0 is left out, so the middle point
        // sits at the plot's centre.
        let (cx, cy) = ((LEFT + 400.0 - RIGHT) / 2.0, (TOP + 300.0 - BOTTOM) / 2.0);
        let c = p.pixel(cx.round() as u32, cy.round() as u32).unwrap();
        assert_eq!([c.red(), c.green(), c.blue()], PALETTE[0]);
        // The label's ink sits right of the middle point, at its height.
        let ink =
            (cx as u32 + 10..cx as u32 + 60).any(|x| p.pixel(x, cy as u32).unwrap().red() < 100);
        assert!(ink);
    }

    #[test]
    fn a_log_axis_begins_and_ends_on_a_tick() {
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9 * y)
        };
        // A study's wall-clock times, 0.23-12 s: 0.2 to 20 in 1-2-5 steps.
        let (a, b, t) = log_axis(0.228, 12.0).unwrap();
        assert!(
            (a - 0.2).abs() < 1e-12 && (b - 20.0).abs() < 1e-9,
            "{a} {b}"
        );
        assert!(close(&t, &[0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0]), "{t:?}");
        // Its errors, 0.006-0.31: 0.005 to 0.5.
        let (a, b, t) = log_axis(0.006, 0.31).unwrap();
        assert!(
            (a - 0.005).abs() < 1e-12 && (b - 0.5).abs() < 1e-12,
            "{a} {b}"
        );
        assert_eq!(t.len(), 7, "{t:?}");
        // Six decades: the powers of ten; less than a factor of three: every mantissa; a
        // single value: no widening.
        let (a, b, t) = log_axis(0.003, 2000.0).unwrap();
        assert!(
            (a - 0.001).abs() < 1e-12 && (b - 10000.0).abs() < 1e-6,
            "{a} {b}"
        );
        assert_eq!(t.len(), 8, "{t:?}");
        let (a, b, t) = log_axis(2.5, 6.5).unwrap();
        assert!(
            (a - 2.0).abs() < 1e-12 && (b - 7.0).abs() < 1e-12,
            "{a} {b}"
        );
        assert_eq!(t.len(), 6, "{t:?}");
        assert_eq!(log_axis(2.5, 2.6), None);
        // Drawn: the first and last ticks lie at the plot's ends, 3 % of the axis inside.
        let chart = Chart {
            series: vec![Series {
                label: "runs".into(),
                points: vec![(0.228, 0.3), (1.5, 0.1), (12.0, 0.006)],
                mark: Mark::Circle,
                color: PALETTE[0],
            }],
            x_log: true,
            y_log: true,
            ..Chart::default()
        };
        let (_, xr, yr) = layout(&chart, 1000, 640);
        for r in [&xr, &yr] {
            let ticks = Axes::ticks(r, true, 8);
            let span = r.hi - r.lo;
            assert!(
                (ticks[0].0 - r.lo - 0.03 / 1.06 * span).abs() < 1e-9,
                "{ticks:?}"
            );
            let last = ticks.last().unwrap().0;
            assert!((r.hi - last - 0.03 / 1.06 * span).abs() < 1e-9, "{ticks:?}");
        }
        let labels: Vec<String> = Axes::ticks(&xr, true, 8).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0.2", "0.5", "1", "2", "5", "10", "20"]);
    }

    #[test]
    fn every_point_label_sits_by_its_point_and_clear_of_the_others() {
        // A resolution study's cost chart: six runs, each a column of four error measures, the
        // labels beside each run's highest point (the RMS, which grows a little with the cost).
        let times = [0.228, 0.70, 1.55, 2.95, 5.9, 12.1];
        let measures = [
            [0.268, 0.291, 0.301, 0.309, 0.314, 0.319],
            [0.141, 0.172, 0.186, 0.196, 0.201, 0.205],
        ];
        let mut series: Vec<Series> = measures
            .iter()
            .enumerate()
            .map(|(m, v)| Series {
                label: format!("measure {m}"),
                points: times.iter().copied().zip(v.iter().copied()).collect(),
                mark: Mark::MARKERS[m],
                color: PALETTE[m],
            })
            .collect();
        series.push(Series {
            label: "vs finest".into(),
            points: times
                .iter()
                .zip([0.054, 0.024, 0.011, 0.006, 0.003])
                .map(|(&t, e)| (t, e))
                .collect(),
            mark: Mark::Triangle,
            color: PALETTE[2],
        });
        let labels = times
            .iter()
            .zip([800, 1800, 3200, 5000, 7200, 12800])
            .zip([
                "0.0073",
                "0.0048667",
                "0.00365",
                "0.00292",
                "0.0024333",
                "0.001825",
            ])
            .zip(measures[0])
            .map(|(((&x, n), dx), y)| PointLabel {
                x,
                y,
                text: format!("dx = {dx}, N = {n}"),
            })
            .collect();
        let chart = Chart {
            series,
            x_log: true,
            y_log: true,
            labels,
            ..Chart::default()
        };
        let (ax, _, _) = layout(&chart, 1000, 640);
        let boxes = label_boxes(&ax, &chart);
        assert_eq!(boxes.len(), 6);
        let h = TextStyle::Small.height() as f32;
        let sized: Vec<(f32, f32, f32, f32)> = boxes
            .iter()
            .map(|(text, (l, t))| (*l, *t, text_width(text, TextStyle::Small) as f32, h))
            .collect();
        for (k, (b, lab)) in sized.iter().zip(&chart.labels).enumerate() {
            let p = ax.map(lab.x, lab.y).unwrap();
            let d = box_distance(*b, p);
            assert!(d <= 14.0, "label {k} is {d} px from its point: {b:?} {p:?}");
            for (j, o) in sized.iter().enumerate().take(k) {
                let apart =
                    b.0 >= o.0 + o.2 || o.0 >= b.0 + b.2 || b.1 >= o.1 + o.3 || o.1 >= b.1 + b.3;
                assert!(apart, "labels {j} and {k} overlap: {o:?} {b:?}");
            }
            assert!(b.0 >= ax.l && b.0 + b.2 <= ax.r && b.1 >= ax.t && b.1 + b.3 <= ax.b);
        }
    }

    #[test]
    fn a_legend_leaves_every_corner_s_data_visible() {
        let ax = Axes {
            l: 50.0,
            t: 30.0,
            r: 550.0,
            b: 430.0,
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
            x_log: false,
            y_log: false,
        };
        let (w, h) = (150.0, 60.0);
        let in_box = |(l, t): (f32, f32), p: &(f32, f32)| {
            p.0 >= l - 4.0 && p.0 <= l + w + 4.0 && p.1 >= t - 4.0 && p.1 <= t + h + 4.0
        };
        // A free corner is taken.
        let some = [(60.0, 40.0), (540.0, 40.0), (60.0, 420.0)];
        let place = legend_place(&ax, w, h, &some);
        assert_eq!(place, (550.0 - 8.0 - w, 430.0 - 8.0 - h));
        // With data in all four, the box goes where it hides none of them.
        let all = [(60.0, 40.0), (540.0, 40.0), (60.0, 420.0), (540.0, 420.0)];
        let place = legend_place(&ax, w, h, &all);
        assert!(all.iter().all(|p| !in_box(place, p)), "{place:?}");
    }

    #[test]
    fn lines_markers_and_legend_leave_pixels() {
        let chart = Chart {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    label: "line".into(),
                    points: vec![(0.0, 0.0), (1.0, 1.0)],
                    mark: Mark::Line,
                    color: PALETTE[0],
                },
                Series {
                    label: "points".into(),
                    points: vec![(0.5, 0.2)],
                    mark: Mark::Square,
                    color: PALETTE[1],
                },
            ],
            ..Chart::default()
        };
        let p = draw(&chart, 400, 300);
        let count = |c: [u8; 3]| {
            p.pixels()
                .iter()
                .filter(|px| [px.red(), px.green(), px.blue()] == c)
                .count()
        };
        assert!(count(PALETTE[0]) > 100);
        assert!(count(PALETTE[1]) > 20);
    }

    #[test]
    fn a_missing_value_breaks_the_line() {
        let nan = f64::NAN;
        let chart = Chart {
            series: vec![Series {
                label: "gap".into(),
                points: vec![(0.0, 0.0), (0.2, 0.0), (0.5, nan), (0.8, 0.0), (1.0, 0.0)],
                mark: Mark::Line,
                color: PALETTE[0],
            }],
            ..Chart::default()
        };
        let p = draw(&chart, 400, 300);
        let ax_y = (TOP + (300.0 - BOTTOM)) / 2.0;
        let line_at = |x: f32| {
            (ax_y as u32 - 3..ax_y as u32 + 3).any(|y| {
                let c = p.pixel(x as u32, y).unwrap();
                [c.red(), c.green(), c.blue()] == PALETTE[0]
            })
        };
        let x_at = |f: f32| LEFT + f * (400.0 - RIGHT - LEFT);
        assert!(line_at(x_at(0.1)) && line_at(x_at(0.9)));
        assert!(!line_at(x_at(0.5)));
    }
}
