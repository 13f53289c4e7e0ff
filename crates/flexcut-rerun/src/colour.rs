//! Colour maps, fixed colour scales per quantity kind, engineering units and colour-bar legends.
//!
//! A quantity kind (von Mises stress, a cylinder force, a chip thickness) gets one map and one
//! range for the whole run, chosen once from all its values: sequential (0 to the largest) for a
//! quantity that never goes negative, diverging (symmetric about 0) otherwise. So a colour means
//! the same value in every frame, and the legend can say which.

/// Sequential colour map (dark blue -> cyan -> green -> yellow -> red) of s in [0, 1].
pub fn colour_seq(s: f64) -> [u8; 4] {
    let s = if s.is_finite() { s.clamp(0.0, 1.0) } else { 0.0 };
    let stops = [[0.19, 0.07, 0.55], [0.0, 0.65, 0.9], [0.2, 0.85, 0.35], [0.98, 0.85, 0.1], [0.85, 0.1, 0.05]];
    let x = s * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| ((stops[i][k] * (1.0 - f) + stops[i + 1][k] * f) * 255.0).round() as u8;
    [c(0), c(1), c(2), 255]
}

/// Diverging colour map (blue for s = -1, grey for 0, red for +1).
pub fn colour_div(s: f64) -> [u8; 4] {
    let s = if s.is_finite() { s.clamp(-1.0, 1.0) } else { 0.0 };
    let g = [0.75, 0.75, 0.75];
    let e = if s < 0.0 { [0.1, 0.25, 0.9] } else { [0.9, 0.12, 0.1] };
    let a = s.abs();
    let c = |k: usize| ((g[k] * (1.0 - a) + e[k] * a) * 255.0).round() as u8;
    [c(0), c(1), c(2), 255]
}

pub(crate) fn color(c: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// Which map a scale uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourMap {
    /// 0 .. max
    Sequential,
    /// -max .. +max
    Diverging,
}

/// A fixed colour scale of one quantity kind.
#[derive(Debug, Clone)]
pub struct Scale {
    /// what the colour shows, without unit, e.g. "von Mises stress"
    pub quantity: String,
    /// the SI unit of the values, e.g. "Pa"
    pub unit: String,
    /// sequential (values >= 0) or diverging (signed values)
    pub map: ColourMap,
    /// the value at full colour, in the SI unit (sequential: the top; diverging: +-)
    pub max: f64,
    /// smallest and largest value seen, SI unit
    pub seen: (f64, f64),
}

impl Scale {
    /// The scale of values seen in [lo, hi] (SI unit).
    pub fn of(quantity: &str, unit: &str, lo: f64, hi: f64) -> Self {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 0.0) };
        let map = if lo < 0.0 { ColourMap::Diverging } else { ColourMap::Sequential };
        let max = lo.abs().max(hi.abs());
        Scale { quantity: quantity.to_string(), unit: unit.to_string(), map, max, seen: (lo, hi) }
    }

    /// The RGBA colour of value v (SI unit).
    pub fn colour(&self, v: f64) -> [u8; 4] {
        let x = if self.max > 0.0 { v / self.max } else { 0.0 };
        match self.map {
            ColourMap::Sequential => colour_seq(x),
            ColourMap::Diverging => colour_div(x),
        }
    }

    /// The colours of many values.
    pub fn colours(&self, v: &[f32]) -> Vec<rerun::Color> {
        v.iter().map(|x| color(self.colour(*x as f64))).collect()
    }

    /// The bottom of the colour range (SI unit).
    pub fn min(&self) -> f64 {
        match self.map {
            ColourMap::Sequential => 0.0,
            ColourMap::Diverging => -self.max,
        }
    }

    /// "von Mises stress [MPa]" in the display unit of this scale.
    pub fn title(&self) -> String {
        let (u, _) = display_unit(&self.unit, self.max);
        if u.is_empty() { self.quantity.clone() } else { format!("{} [{u}]", self.quantity) }
    }

    /// One line for the info text: range, map and values seen.
    pub fn describe(&self) -> String {
        let map = match self.map {
            ColourMap::Sequential => "dark blue (0) -> cyan -> green -> yellow -> red (max)",
            ColourMap::Diverging => "blue (-max) -> grey (0) -> red (+max)",
        };
        let r = self.max;
        format!("{}: {} .. {} fixed over the recording, {map}; values seen {} .. {}", self.quantity, eng_as(self.min(), &self.unit, r), eng_as(self.max, &self.unit, r), eng_as(self.seen.0, &self.unit, r), eng_as(self.seen.1, &self.unit, r))
    }
}

/// Splits "force [N]" into ("force", "N"); no brackets: (text, "").
pub fn split_unit(quantity: &str) -> (&str, &str) {
    match (quantity.rfind('['), quantity.rfind(']')) {
        (Some(a), Some(b)) if b > a => (quantity[..a].trim(), &quantity[a + 1..b]),
        _ => (quantity.trim(), ""),
    }
}

/// The display unit for values up to `max` of an SI unit, and the factor SI -> display:
/// N -> kN / MN, N m -> kN m, Pa -> kPa / MPa, m -> mm below 1 m, W -> kW, N/m -> kN/m /
/// MN/m, J -> kJ. Other units stay.
pub fn display_unit(unit: &str, max: f64) -> (String, f64) {
    let m = max.abs();
    match unit {
        "N" if m >= 1e6 => ("MN".into(), 1e-6),
        "N" if m >= 1e3 => ("kN".into(), 1e-3),
        "N m" if m >= 1e3 => ("kN m".into(), 1e-3),
        "Pa" if m >= 1e6 => ("MPa".into(), 1e-6),
        "Pa" if m >= 1e3 => ("kPa".into(), 1e-3),
        "m" if m < 1.0 => ("mm".into(), 1e3),
        "W" if m >= 1e3 => ("kW".into(), 1e-3),
        "N/m" if m >= 1e6 => ("MN/m".into(), 1e-6),
        "N/m" if m >= 1e3 => ("kN/m".into(), 1e-3),
        "J" if m >= 1e3 => ("kJ".into(), 1e-3),
        _ => (unit.to_string(), 1.0),
    }
}

/// A value in engineering notation with its display unit, e.g. "12.3 kN", "364.6 MPa".
pub fn eng(v: f64, unit: &str) -> String {
    eng_as(v, unit, v)
}

/// `v` in the display unit that `reference` gets (the ends of one range in one unit).
pub fn eng_as(v: f64, unit: &str, reference: f64) -> String {
    if !v.is_finite() {
        return format!("{v} {unit}");
    }
    let (u, f) = display_unit(unit, reference);
    let x = v * f;
    let a = x.abs();
    let digits = if a == 0.0 || a >= 100.0 {
        1
    } else if a >= 10.0 {
        2
    } else {
        3
    };
    let s = if a != 0.0 && !(1e-3..1e6).contains(&a) { format!("{x:.3e}") } else { format!("{x:.digits$}") };
    if u.is_empty() || u == "-" { s } else { format!("{s} {u}") }
}

/// Width and height of a colour-bar image [px].
const BAR: (u32, u32) = (256, 24);

/// The colour bar of a scale as an RGB image, low values on the left.
pub(crate) fn bar_image(scale: &Scale) -> rerun::Image {
    let (w, h) = BAR;
    let mut px = Vec::with_capacity((w * h * 3) as usize);
    for _ in 0..h {
        for x in 0..w {
            let v = scale.min() + (scale.max - scale.min()) * (x as f64 + 0.5) / w as f64;
            let c = scale.colour(v);
            px.extend_from_slice(&c[..3]);
        }
    }
    rerun::Image::from_rgb24(px, [w, h])
}

/// Tick marks under the bar (pixel positions) with value labels in the display unit: the two
/// ends, the middle and the quarters.
pub(crate) fn bar_ticks(scale: &Scale) -> (Vec<[f32; 2]>, Vec<String>) {
    let (w, h) = BAR;
    let (u, f) = display_unit(&scale.unit, scale.max);
    let mut pos = Vec::new();
    let mut lab = Vec::new();
    for i in 0..=4 {
        let s = i as f64 / 4.0;
        let v = scale.min() + (scale.max - scale.min()) * s;
        pos.push([(s * w as f64) as f32, h as f32 + 6.0]);
        let x = v * f;
        let txt = if x.abs() >= 100.0 || x == 0.0 {
            format!("{x:.0}")
        } else if x.abs() >= 10.0 {
            format!("{x:.1}")
        } else {
            format!("{x:.3}")
        };
        lab.push(if i == 4 && !u.is_empty() && u != "-" { format!("{txt} {u}") } else { txt });
    }
    (pos, lab)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn engineering_notation_picks_the_unit_engineers_read() {
        assert_eq!(eng(86_560.0, "N"), "86.56 kN");
        assert_eq!(eng(364.6e6, "Pa"), "364.6 MPa");
        assert_eq!(eng(0.117e-3, "m"), "0.117 mm");
        assert_eq!(eng(4.07, "Hz"), "4.070 Hz");
        assert_eq!(eng(-2.5e3, "N"), "-2.500 kN");
    }

    #[test]
    fn a_signed_quantity_gets_the_diverging_map_for_the_whole_run() {
        let s = Scale::of("force", "N", -177e3, 112e3);
        assert_eq!(s.map, ColourMap::Diverging);
        assert_eq!(s.max, 177e3);
        assert_eq!(s.colour(0.0), colour_div(0.0));
        assert_eq!(s.colour(112e3), colour_div(112.0 / 177.0));
        let p = Scale::of("von Mises stress", "Pa", 0.0, 2e8);
        assert_eq!(p.map, ColourMap::Sequential);
        assert_eq!(p.title(), "von Mises stress [MPa]");
        assert_eq!(p.colour(2e8), colour_seq(1.0));
        assert_eq!(split_unit("force on the pick [N]"), ("force on the pick", "N"));
    }
}
