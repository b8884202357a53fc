//! Colours: a qualitative palette for curves and modes, a sequential map for parameter
//! values, and a diverging map for stability charts.

use plotters::style::RGBColor;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub(crate) fn rgb(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }

    fn lerp(self, other: Rgb, t: f64) -> Rgb {
        let f = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
        Rgb(f(self.0, other.0), f(self.1, other.1), f(self.2, other.2))
    }
}

/// Qualitative palette (Tableau 10 order, colour-blind friendlier than the plotters default).
const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),  // blue
    Rgb(255, 127, 14),  // orange
    Rgb(44, 160, 44),   // green
    Rgb(214, 39, 40),   // red
    Rgb(148, 103, 189), // purple
    Rgb(140, 86, 75),   // brown
    Rgb(227, 119, 194), // pink
    Rgb(127, 127, 127), // grey
    Rgb(188, 189, 34),  // olive
    Rgb(23, 190, 207),  // cyan
];

/// The `i`-th colour of the qualitative palette (cycles).
pub(crate) fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Colours for curves drawn over a red/blue map: dark and distinct from both sides.
const OVERLAY: [Rgb; 5] = [
    Rgb(0, 0, 0),
    Rgb(27, 120, 55),
    Rgb(118, 42, 131),
    Rgb(140, 81, 10),
    Rgb(90, 90, 90),
];

pub(crate) fn overlay(i: usize) -> Rgb {
    OVERLAY[i % OVERLAY.len()]
}

fn piecewise(stops: &[Rgb], t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let n = stops.len() - 1;
    let s = t * n as f64;
    let i = (s.floor() as usize).min(n - 1);
    stops[i].lerp(stops[i + 1], s - i as f64)
}

/// Viridis (sampled at ninths, stopped before the palest yellow so markers stay visible on
/// white); `t` in 0..=1.
pub(crate) fn sequential(t: f64) -> Rgb {
    const V: [Rgb; 8] = [
        Rgb(68, 1, 84),
        Rgb(72, 40, 120),
        Rgb(62, 73, 137),
        Rgb(49, 104, 142),
        Rgb(38, 130, 142),
        Rgb(31, 158, 137),
        Rgb(53, 183, 121),
        Rgb(144, 215, 67),
    ];
    piecewise(&V, t)
}

/// Diverging map for stability: `s` in -1..=1 is the signed distance from the neutral
/// value as a fraction of the colour limit. Stable (`s < 0`) is blue, unstable (`s > 0`)
/// red (ColorBrewer RdBu). The two sides do not meet in white: a barely unstable cell is a
/// clear light red, a barely stable one a light blue, so the boundary is always visible.
pub(crate) fn diverging(s: f64) -> Rgb {
    const BLUE: [Rgb; 5] = [
        Rgb(171, 210, 230),
        Rgb(146, 197, 222),
        Rgb(67, 147, 195),
        Rgb(33, 102, 172),
        Rgb(5, 48, 97),
    ];
    const RED: [Rgb; 5] = [
        Rgb(249, 190, 160),
        Rgb(244, 165, 130),
        Rgb(214, 96, 77),
        Rgb(178, 24, 43),
        Rgb(103, 0, 31),
    ];
    if s > 0.0 {
        piecewise(&RED, s)
    } else {
        piecewise(&BLUE, -s)
    }
}

/// Colour of cells without a value.
pub(crate) const MISSING: Rgb = Rgb(200, 200, 200);

#[cfg(test)]
mod tests {
    use super::*;

    fn lum(c: Rgb) -> f64 {
        0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64
    }

    #[test]
    fn diverging_sides_are_distinct_and_darken_away_from_neutral() {
        let barely_unstable = diverging(1e-9);
        let barely_stable = diverging(-1e-9);
        assert!(barely_unstable.0 > barely_unstable.2, "red side is red");
        assert!(barely_stable.2 > barely_stable.0, "blue side is blue");
        for k in 0..10 {
            let a = k as f64 / 10.0;
            let b = (k + 1) as f64 / 10.0;
            assert!(lum(diverging(b)) < lum(diverging(a)));
            assert!(lum(diverging(-b)) < lum(diverging(-a)));
        }
        assert_eq!(diverging(5.0), diverging(1.0), "clipped");
    }

    #[test]
    fn sequential_ends_and_clamps() {
        assert_eq!(sequential(0.0), Rgb(68, 1, 84));
        assert_eq!(sequential(1.0), Rgb(144, 215, 67));
        assert_eq!(sequential(-3.0), sequential(0.0));
        assert_eq!(sequential(f64::NAN), sequential(0.0));
        assert_ne!(palette(0), palette(1));
        assert_eq!(palette(10), palette(0));
    }
}
