//! Colours for terminals as they are: 24-bit where COLORTERM says so, else the 256-colour
//! palette, else the 16 ANSI colours, and none at all under NO_COLOR (https://no-color.org),
//! where the particle view shows the field by glyph density instead.

use ratatui::style::Color;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourMode {
    TrueColour,
    Palette256,
    Ansi16,
    /// NO_COLOR: no colour at all.
    Monochrome,
}

impl ColourMode {
    /// From the environment, the way most terminal programs read it.
    pub fn detect() -> Self {
        Self::from_env(|k| std::env::var(k).ok())
    }

    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Self {
        if var("NO_COLOR").is_some_and(|v| !v.is_empty()) {
            return Self::Monochrome;
        }
        let colorterm = var("COLORTERM").unwrap_or_default().to_lowercase();
        if colorterm == "truecolor" || colorterm == "24bit" {
            return Self::TrueColour;
        }
        let term = var("TERM").unwrap_or_default();
        if term.contains("256color") || term.contains("direct") {
            Self::Palette256
        } else if term == "dumb" {
            Self::Monochrome
        } else {
            Self::Ansi16
        }
    }

    pub fn has_colour(self) -> bool {
        self != Self::Monochrome
    }

    /// A colour, or the default foreground without colour.
    pub fn rgb(self, r: u8, g: u8, b: u8) -> Color {
        match self {
            Self::TrueColour => Color::Rgb(r, g, b),
            Self::Palette256 => Color::Indexed(cube_index(r, g, b)),
            Self::Ansi16 => nearest_ansi(r, g, b),
            Self::Monochrome => Color::Reset,
        }
    }

    /// The colour of a field value scaled to [0, 1] (blue, cyan, green, yellow, red).
    pub fn ramp(self, x: f64) -> Color {
        let (r, g, b) = ramp_rgb(x);
        self.rgb(r, g, b)
    }

    /// The colour of a field value as [`ColourMode::ramp`], dimmed by `fade` (0: not at all,
    /// 1: to the dark grey of the background) for particles farther back in a view of space.
    /// Sixteen colours cannot dim (the ramp would turn into other colours): there, and without
    /// colour, `fade` is ignored.
    pub fn ramp_faded(self, x: f64, fade: f64) -> Color {
        match self {
            Self::TrueColour | Self::Palette256 => {
                let (r, g, b) = ramp_rgb(x);
                let f = fade.clamp(0.0, 1.0);
                let dim = |v: u8| (f64::from(v) + f * (FAR - f64::from(v))).round() as u8;
                self.rgb(dim(r), dim(g), dim(b))
            }
            _ => self.ramp(x),
        }
    }

    /// A fixed colour by index for chart series.
    pub fn series(self, k: usize) -> Color {
        const C: [(u8, u8, u8); 6] = [
            (80, 170, 255),
            (255, 170, 60),
            (120, 220, 120),
            (230, 110, 230),
            (240, 240, 110),
            (120, 230, 230),
        ];
        let (r, g, b) = C[k % C.len()];
        self.rgb(r, g, b)
    }
}

/// What far particles fade towards: a dark grey, which reads as farther on dark terminals and
/// stays visible on light ones.
const FAR: f64 = 40.0;

/// Number of colour bins the particle view groups particles into.
pub const BINS: usize = 16;

/// A cool-to-warm ramp, readable on dark and light backgrounds and on projectors.
pub fn ramp_rgb(x: f64) -> (u8, u8, u8) {
    const STOPS: [(f64, (f64, f64, f64)); 5] = [
        (0.0, (40.0, 90.0, 255.0)),
        (0.25, (0.0, 200.0, 230.0)),
        (0.5, (60.0, 220.0, 80.0)),
        (0.75, (250.0, 210.0, 0.0)),
        (1.0, (240.0, 40.0, 30.0)),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let k = STOPS
        .iter()
        .rposition(|s| s.0 <= x)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let (x0, a) = STOPS[k];
    let (x1, b) = STOPS[k + 1];
    let f = (x - x0) / (x1 - x0);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The xterm 256-colour cube entry nearest to (r, g, b).
fn cube_index(r: u8, g: u8, b: u8) -> u8 {
    const LEVELS: [u8; 6] = [0, 95, 135, 175, 215, 255];
    let q = |v: u8| {
        (0..6)
            .min_by_key(|&i| (LEVELS[i] as i32 - v as i32).abs())
            .unwrap_or(0) as u8
    };
    16 + 36 * q(r) + 6 * q(g) + q(b)
}

fn nearest_ansi(r: u8, g: u8, b: u8) -> Color {
    const ANSI: [(Color, (i32, i32, i32)); 12] = [
        (Color::Blue, (0, 0, 205)),
        (Color::LightBlue, (92, 92, 255)),
        (Color::Cyan, (0, 205, 205)),
        (Color::LightCyan, (0, 255, 255)),
        (Color::Green, (0, 205, 0)),
        (Color::LightGreen, (0, 255, 0)),
        (Color::Yellow, (205, 205, 0)),
        (Color::LightYellow, (255, 255, 0)),
        (Color::Red, (205, 0, 0)),
        (Color::LightRed, (255, 0, 0)),
        (Color::Magenta, (205, 0, 205)),
        (Color::Gray, (229, 229, 229)),
    ];
    let d = |c: (i32, i32, i32)| {
        let (dr, dg, db) = (c.0 - r as i32, c.1 - g as i32, c.2 - b as i32);
        dr * dr + dg * dg + db * db
    };
    ANSI.iter()
        .min_by_key(|(_, c)| d(*c))
        .map_or(Color::Reset, |(c, _)| *c)
}

/// Glyphs of increasing ink for the monochrome particle view.
pub const DENSITY_GLYPHS: [char; 6] = ['·', ':', '+', '*', '#', '@'];

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let v: Vec<(String, String)> = pairs
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        move |k| v.iter().find(|(a, _)| a == k).map(|(_, b)| b.clone())
    }

    #[test]
    fn detection() {
        use ColourMode::*;
        assert_eq!(
            ColourMode::from_env(env(&[("COLORTERM", "truecolor")])),
            TrueColour
        );
        assert_eq!(
            ColourMode::from_env(env(&[("TERM", "xterm-256color")])),
            Palette256
        );
        assert_eq!(ColourMode::from_env(env(&[("TERM", "xterm")])), Ansi16);
        assert_eq!(
            ColourMode::from_env(env(&[("NO_COLOR", "1"), ("COLORTERM", "truecolor")])),
            Monochrome
        );
        // An empty NO_COLOR does not count (no-color.org).
        assert_eq!(
            ColourMode::from_env(env(&[("NO_COLOR", ""), ("COLORTERM", "24bit")])),
            TrueColour
        );
    }

    #[test]
    fn ramp_ends_and_palettes() {
        assert_eq!(ramp_rgb(0.0), (40, 90, 255));
        assert_eq!(ramp_rgb(1.0), (240, 40, 30));
        assert_eq!(ramp_rgb(f64::NAN), (240, 40, 30));
        assert_eq!(cube_index(0, 0, 0), 16);
        assert_eq!(cube_index(255, 255, 255), 231);
        assert_eq!(ColourMode::Ansi16.ramp(0.0), Color::LightBlue);
        assert_eq!(ColourMode::Ansi16.ramp(1.0), Color::LightRed);
        assert_eq!(ColourMode::Monochrome.ramp(0.5), Color::Reset);
        // Far particles dim towards the background grey; sixteen colours keep theirs.
        assert_eq!(
            ColourMode::TrueColour.ramp_faded(1.0, 0.0),
            Color::Rgb(240, 40, 30)
        );
        assert_eq!(
            ColourMode::TrueColour.ramp_faded(1.0, 0.5),
            Color::Rgb(140, 40, 35)
        );
        assert_eq!(ColourMode::Ansi16.ramp_faded(1.0, 0.5), Color::LightRed);
    }
}
