//! Text from the embedded Noto Sans Mono bitmaps (anti-aliased, one byte of coverage per pixel),
//! so that images render the same on any machine, with no system fonts. The font has no Greek:
//! Greek letters are spelled out (`p/(ρgH)` reads `p/(rho gH)`); other glyphs outside it are
//! drawn as `?`.

use noto_sans_mono_bitmap::{FontWeight, RasterHeight, get_raster, get_raster_width};
use tiny_skia::Pixmap;

/// A text style: raster height in pixels and weight.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextStyle {
    /// 16 px, for tick labels and legends.
    Small,
    /// 20 px, for axis labels.
    Normal,
    /// 24 px bold, for titles and the time label.
    Title,
}

impl TextStyle {
    fn font(self) -> (FontWeight, RasterHeight) {
        match self {
            TextStyle::Small => (FontWeight::Regular, RasterHeight::Size16),
            TextStyle::Normal => (FontWeight::Regular, RasterHeight::Size20),
            TextStyle::Title => (FontWeight::Bold, RasterHeight::Size24),
        }
    }

    /// Line height in pixels.
    pub fn height(self) -> u32 {
        self.font().1.val() as u32
    }

    /// Advance of one character in pixels (the font is monospaced).
    pub fn advance(self) -> u32 {
        let (w, h) = self.font();
        get_raster_width(w, h) as u32
    }
}

/// Width of `text` in pixels.
pub fn text_width(text: &str, style: TextStyle) -> u32 {
    spelled(text).chars().count() as u32 * style.advance()
}

/// The Greek letters that labels use, by name.
const GREEK: &[(char, &str)] = &[
    ('α', "alpha"),
    ('γ', "gamma"),
    ('δ', "delta"),
    ('Δ', "Delta"),
    ('ε', "eps"),
    ('η', "eta"),
    ('θ', "theta"),
    ('λ', "lambda"),
    ('μ', "mu"),
    ('ν', "nu"),
    ('π', "pi"),
    ('ρ', "rho"),
    ('σ', "sigma"),
    ('τ', "tau"),
    ('φ', "phi"),
    ('ω', "omega"),
];

/// `text` with its Greek letters spelled out, followed by a space where a letter or digit
/// follows (`ρgH` → `rho gH`), since the font cannot draw them.
fn spelled(text: &str) -> std::borrow::Cow<'_, str> {
    let name = |c: char| GREEK.iter().find(|g| g.0 == c).map(|g| g.1);
    if !text.chars().any(|c| name(c).is_some()) {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + 8);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match name(c) {
            Some(n) => {
                out.push_str(n);
                if chars.peek().is_some_and(|next| next.is_alphanumeric()) {
                    out.push(' ');
                }
            }
            None => out.push(c),
        }
    }
    out.into()
}

/// Where `(x, y)` sits on the text box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    TopLeft,
    TopCenter,
    TopRight,
    /// Vertically centred at y, left edge at x.
    MiddleLeft,
    /// Vertically centred at y, right edge at x.
    MiddleRight,
}

/// Draws `text` horizontally, blending glyph coverage with `rgb` over what is there.
pub fn draw_text(
    pixmap: &mut Pixmap,
    text: &str,
    x: f32,
    y: f32,
    anchor: Anchor,
    style: TextStyle,
    rgb: [u8; 3],
) {
    let text = &*spelled(text);
    let (w, h) = (text_width(text, style) as f32, style.height() as f32);
    let (left, top) = match anchor {
        Anchor::TopLeft => (x, y),
        Anchor::TopCenter => (x - w / 2.0, y),
        Anchor::TopRight => (x - w, y),
        Anchor::MiddleLeft => (x, y - h / 2.0),
        Anchor::MiddleRight => (x - w, y - h / 2.0),
    };
    let (left, top) = (left.round() as i64, top.round() as i64);
    let advance = style.advance() as i64;
    for (k, c) in text.chars().enumerate() {
        glyph(pixmap, c, style, rgb, |gx, gy| {
            (left + k as i64 * advance + gx, top + gy)
        });
    }
}

/// Draws `text` rotated 90° counter-clockwise (reading upwards), centred on (x, y).
pub fn draw_text_vertical(
    pixmap: &mut Pixmap,
    text: &str,
    x: f32,
    y: f32,
    style: TextStyle,
    rgb: [u8; 3],
) {
    let text = &*spelled(text);
    let (w, h) = (text_width(text, style) as i64, style.height() as i64);
    // The text's baseline runs upwards from (left, bottom).
    let left = x.round() as i64 - h / 2;
    let bottom = y.round() as i64 + w / 2;
    let advance = style.advance() as i64;
    for (k, c) in text.chars().enumerate() {
        glyph(pixmap, c, style, rgb, |gx, gy| {
            (left + gy, bottom - (k as i64 * advance + gx))
        });
    }
}

/// Blends one glyph; `place` maps glyph pixel (gx, gy) to image pixel.
fn glyph(
    pixmap: &mut Pixmap,
    c: char,
    style: TextStyle,
    rgb: [u8; 3],
    place: impl Fn(i64, i64) -> (i64, i64),
) {
    let (weight, size) = style.font();
    let Some(raster) = get_raster(c, weight, size).or_else(|| get_raster('?', weight, size)) else {
        return;
    };
    let (width, height) = (pixmap.width() as i64, pixmap.height() as i64);
    let data = pixmap.data_mut();
    for (gy, row) in raster.rows().enumerate() {
        for (gx, &cover) in row.iter().enumerate() {
            if cover == 0 {
                continue;
            }
            let (px, py) = place(gx as i64, gy as i64);
            if px < 0 || py < 0 || px >= width || py >= height {
                continue;
            }
            let i = 4 * (py * width + px) as usize;
            let a = cover as u32;
            // Premultiplied source-over of an opaque colour with coverage a.
            for (ch, &src) in rgb.iter().enumerate() {
                let dst = data[i + ch] as u32;
                data[i + ch] = ((src as u32 * a + dst * (255 - a) + 127) / 255) as u8;
            }
            let dst = data[i + 3] as u32;
            data[i + 3] = ((255 * a + dst * (255 - a) + 127) / 255) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greek_is_spelled_out() {
        assert_eq!(spelled("p/(ρgH)"), "p/(rho gH)");
        assert_eq!(spelled("δ = 0.1, α"), "delta = 0.1, alpha");
        assert_eq!(spelled("t = 0.2 s"), "t = 0.2 s");
        assert_eq!(
            text_width("ρgH", TextStyle::Small),
            text_width("rho gH", TextStyle::Small)
        );
    }

    #[test]
    fn text_leaves_ink_inside_its_box_only() {
        let mut p = Pixmap::new(200, 60).unwrap();
        p.fill(tiny_skia::Color::WHITE);
        draw_text(
            &mut p,
            "t = 0.20 s",
            10.0,
            10.0,
            Anchor::TopLeft,
            TextStyle::Normal,
            [0, 0, 0],
        );
        let w = text_width("t = 0.20 s", TextStyle::Normal);
        let mut inside = 0;
        for y in 0..60 {
            for x in 0..200 {
                let px = p.pixel(x, y).unwrap();
                if px.red() < 128 {
                    assert!((10..10 + w).contains(&x) && (10..30).contains(&y));
                    inside += 1;
                }
            }
        }
        assert!(inside > 50, "{inside} dark pixels");
    }
}
