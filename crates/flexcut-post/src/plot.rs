//! Plots (plotters): line plots of time histories and spectra, and published-vs-computed
//! comparisons with their tolerance band, each written as PNG and SVG (to temporary names,
//! then renamed). Text uses the bundled DejaVu Sans (fonts/, its licence next to it), so
//! plots need no system fonts.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::PostError;

static FONT: Once = Once::new();

fn font() {
    FONT.call_once(|| {
        // the bundled file is a valid TrueType font; a failure would only lose the text
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../fonts/DejaVuSans.ttf"));
    });
}

/// One line of a plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// legend entry
    pub label: String,
    /// abscissae
    pub x: Vec<f64>,
    /// ordinates
    pub y: Vec<f64>,
}

fn err(path: &Path, e: impl std::fmt::Display) -> PostError {
    PostError::Write { path: path.to_path_buf(), msg: e.to_string() }
}

const COLOURS: [RGBColor; 6] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14), RGBColor(23, 190, 207)];

fn range(v: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite() && (!log || *x > 0.0)) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return if log { (1e-12, 1.0) } else { (0.0, 1.0) };
    }
    if log {
        (lo * 0.8, hi * 1.25)
    } else if hi - lo < 1e-300 + 1e-12 * hi.abs() {
        (lo - 0.5 - 0.05 * lo.abs(), hi + 0.5 + 0.05 * hi.abs())
    } else {
        let p = 0.05 * (hi - lo);
        (lo - p, hi + p)
    }
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, xl: &str, yl: &str, series: &[Series], log_y: bool) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (x0, x1) = range(series.iter().flat_map(|s| s.x.iter().copied()), false);
    let (y0, y1) = range(series.iter().flat_map(|s| s.y.iter().copied()), log_y);
    let mut b = ChartBuilder::on(&root);
    b.caption(title, ("sans-serif", 22)).margin(12).x_label_area_size(40).y_label_area_size(80);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart.configure_mesh().x_desc(xl).y_desc(yl).label_style(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
            for (i, s) in series.iter().enumerate() {
                let c = COLOURS[i % COLOURS.len()];
                let pts: Vec<(f64, f64)> = s.x.iter().zip(&s.y).filter(|(x, y)| x.is_finite() && y.is_finite() && (!log_y || **y > 0.0)).map(|(x, y)| (*x, *y)).collect();
                chart.draw_series(LineSeries::new(pts, c.stroke_width(2))).map_err(|e| e.to_string())?.label(s.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
            if series.len() > 1 || series.iter().any(|s| !s.label.is_empty()) {
                chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
            }
        }};
    }
    if log_y {
        body!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|e| e.to_string())?);
    } else {
        body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?);
    }
    root.present().map_err(|e| e.to_string())
}

/// A published curve and flexcut's over the same parameter, one colour per curve pair.
pub struct TrendCurve {
    /// the series' name ("X"; empty for the one series of a plot)
    pub label: String,
    /// the published values
    pub published: Series,
    /// flexcut's values (empty: not computed)
    pub computed: Series,
}

fn draw_trends<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, xl: &str, yl: &str, curves: &[TrendCurve]) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let all = || curves.iter().flat_map(|c| [&c.published, &c.computed]);
    let (x0, x1) = range(all().flat_map(|s| s.x.iter().copied()), false);
    let (y0, y1) = range(all().flat_map(|s| s.y.iter().copied()).chain(std::iter::once(0.0)), false);
    let mut chart = ChartBuilder::on(&root).caption(title, ("sans-serif", 20)).margin(12).x_label_area_size(40).y_label_area_size(80).build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc(xl).y_desc(yl).label_style(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
    for (i, c) in curves.iter().enumerate() {
        let col = COLOURS[i % COLOURS.len()];
        let name = |what: &str| if c.label.is_empty() { what.to_string() } else { format!("{} {what}", c.label) };
        let pts = |s: &Series| -> Vec<(f64, f64)> { s.x.iter().zip(&s.y).filter(|(x, y)| x.is_finite() && y.is_finite()).map(|(x, y)| (*x, *y)).collect() };
        // published: a thick line with open squares; flexcut: a thin line with filled dots
        let p = pts(&c.published);
        chart.draw_series(LineSeries::new(p.clone(), col.stroke_width(3))).map_err(|e| e.to_string())?.label(name("published")).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3)));
        chart.draw_series(p.iter().map(|&q| EmptyElement::at(q) + Rectangle::new([(-5, -5), (5, 5)], col.stroke_width(2)))).map_err(|e| e.to_string())?;
        let f = pts(&c.computed);
        if !f.is_empty() {
            chart.draw_series(LineSeries::new(f.clone(), col.stroke_width(1))).map_err(|e| e.to_string())?.label(name("flexcut")).legend(move |(x, y)| EmptyElement::at((x + 10, y)) + Circle::new((0, 0), 5, col.filled()));
            chart.draw_series(f.iter().map(|&q| Circle::new(q, 5, col.filled()))).map_err(|e| e.to_string())?;
        }
    }
    // the legend where it hides the fewest points (it covered the right-hand points of the
    // study 001 drum-depth trend in the default middle-right place)
    let corner = emptiest_corner(all(), (x0, x1), (y0, y1));
    chart.configure_series_labels().position(corner).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Published curves and flexcut's over a swept parameter (a trend), each pair in one colour:
/// published a thick line with squares, flexcut a thin line with dots; PNG 1200 x 700 and SVG.
pub fn trends(stem: &Path, title: &str, x_label: &str, y_label: &str, curves: &[TrendCurve]) -> Result<Vec<PathBuf>, PostError> {
    both(stem, &|p, png| {
        if png { draw_trends(BitMapBackend::new(p, (1200, 700)).into_drawing_area(), title, x_label, y_label, curves) } else { draw_trends(SVGBackend::new(p, (1200, 700)).into_drawing_area(), title, x_label, y_label, curves) }
    })
}

/// Writes `<stem>.png` and `<stem>.svg`; returns their paths.
fn both(stem: &Path, draw: &dyn Fn(&Path, bool) -> Result<(), String>) -> Result<Vec<PathBuf>, PostError> {
    font();
    let mut out = Vec::new();
    for (ext, png) in [("png", true), ("svg", false)] {
        let path = stem.with_extension(ext);
        let tmp = stem.with_extension(format!("partial.{ext}"));
        if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(d).map_err(|e| err(&path, e))?;
        }
        // a failed drawing or rename leaves no partial file behind
        if let Err(e) = draw(&tmp, png).map_err(|e| err(&path, e)).and_then(|_| std::fs::rename(&tmp, &path).map_err(|e| err(&path, e))) {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
        out.push(path);
    }
    Ok(out)
}

/// A line plot of `series` (PNG 1200 x 700 and SVG).
pub fn lines(stem: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], log_y: bool) -> Result<Vec<PathBuf>, PostError> {
    both(stem, &|p, png| {
        if png { draw_lines(BitMapBackend::new(p, (1200, 700)).into_drawing_area(), title, x_label, y_label, series, log_y) } else { draw_lines(SVGBackend::new(p, (1200, 700)).into_drawing_area(), title, x_label, y_label, series, log_y) }
    })
}

/// A computed time history over its reference: both traces, and the computed one's deviation
/// from the reference at the reference's samples.
#[derive(Debug, Clone)]
pub struct Overlaid {
    /// the reference (drawn once per label, black dashed, over the computed traces)
    pub reference: Series,
    /// the computed trace
    pub computed: Series,
    /// computed minus reference at the reference's abscissae
    pub deviation: Series,
}

fn draw_overlay<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, xl: &str, yl: &str, dl: &str, curves: &[Overlaid]) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (_, h) = root.dim_in_pixel();
    let (top, bottom) = root.split_vertically(h * 2 / 3);
    let all = || curves.iter().flat_map(|c| [&c.reference, &c.computed]);
    let (x0, x1) = range(all().flat_map(|s| s.x.iter().copied()), false);
    let (y0, y1) = range(all().flat_map(|s| s.y.iter().copied()), false);
    let pts = |s: &Series| -> Vec<(f64, f64)> { s.x.iter().zip(&s.y).filter(|(x, y)| x.is_finite() && y.is_finite()).map(|(x, y)| (*x, *y)).collect() };
    let mut chart = ChartBuilder::on(&top).caption(title, ("sans-serif", 22)).margin(12).x_label_area_size(30).y_label_area_size(80).build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?;
    chart.configure_mesh().y_desc(yl).label_style(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
    for (i, c) in curves.iter().enumerate() {
        let col = COLOURS[(i + 1) % COLOURS.len()];
        chart.draw_series(LineSeries::new(pts(&c.computed), col.stroke_width(4))).map_err(|e| e.to_string())?.label(c.computed.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(4)));
    }
    let mut drawn: Vec<&str> = Vec::new();
    for c in curves {
        if drawn.contains(&c.reference.label.as_str()) {
            continue;
        }
        drawn.push(&c.reference.label);
        chart.draw_series(DashedLineSeries::new(pts(&c.reference), 8, 5, BLACK.stroke_width(2))).map_err(|e| e.to_string())?.label(c.reference.label.clone()).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    let corner = emptiest_corner(curves.iter().flat_map(|c| [&c.reference, &c.computed]), (x0, x1), (y0, y1));
    chart.configure_series_labels().position(corner).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
    let (d0, d1) = range(curves.iter().flat_map(|c| c.deviation.y.iter().copied()).chain(std::iter::once(0.0)), false);
    let mut dev = ChartBuilder::on(&bottom).margin(12).x_label_area_size(40).y_label_area_size(80).build_cartesian_2d(x0..x1, d0..d1).map_err(|e| e.to_string())?;
    dev.configure_mesh().x_desc(xl).y_desc(dl).label_style(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
    dev.draw_series(LineSeries::new(vec![(x0, 0.0), (x1, 0.0)], BLACK.stroke_width(1))).map_err(|e| e.to_string())?;
    for (i, c) in curves.iter().enumerate() {
        let col = COLOURS[(i + 1) % COLOURS.len()];
        dev.draw_series(LineSeries::new(pts(&c.deviation), col.stroke_width(2))).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The corner of the plot area (a box of 45 % of its width and 25 % of its height) that the
/// fewest points of `series` fall in: where the legend hides the least.
fn emptiest_corner<'a>(series: impl Iterator<Item = &'a Series>, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let mut n = [0usize; 4];
    for s in series {
        for (x, y) in s.x.iter().zip(&s.y) {
            let (u, v) = ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
            let (left, right, low, high) = (u < 0.45, u > 0.55, v < 0.25, v > 0.75);
            for (k, inside) in [high && left, high && right, low && left, low && right].into_iter().enumerate() {
                n[k] += inside as usize;
            }
        }
    }
    let k = (0..4).min_by_key(|&k| (n[k], [1, 0, 3, 2][k])).unwrap_or(1);
    match k {
        0 => SeriesLabelPosition::UpperLeft,
        1 => SeriesLabelPosition::UpperRight,
        2 => SeriesLabelPosition::LowerLeft,
        _ => SeriesLabelPosition::LowerRight,
    }
}

/// Computed time histories over their references (PNG 1200 x 800 and SVG): the traces above,
/// each computed trace's deviation from its reference below (`dev_label` its axis).
pub fn overlay(stem: &Path, title: &str, x_label: &str, y_label: &str, dev_label: &str, curves: &[Overlaid]) -> Result<Vec<PathBuf>, PostError> {
    both(stem, &|p, png| {
        if png { draw_overlay(BitMapBackend::new(p, (1200, 800)).into_drawing_area(), title, x_label, y_label, dev_label, curves) } else { draw_overlay(SVGBackend::new(p, (1200, 800)).into_drawing_area(), title, x_label, y_label, dev_label, curves) }
    })
}

/// One published-vs-computed comparison: its label, the published value, flexcut's value
/// and the relative tolerance.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// the quantity
    pub label: String,
    /// the published value
    pub published: f64,
    /// flexcut's value
    pub computed: f64,
    /// relative tolerance [-]
    pub tolerance: f64,
}

/// The comparison plot's legend, in one line: the published value with its band, flexcut's
/// value inside and outside it.
fn legend_strip<DB: DrawingBackend>(strip: &DrawingArea<DB, Shift>) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let band = RGBColor(31, 119, 180);
    let font = ("sans-serif", 15).into_font().color(&BLACK);
    let y = 18;
    strip.draw(&Rectangle::new([(330, y - 8), (360, y + 8)], band.mix(0.25).filled())).map_err(|e| e.to_string())?;
    strip.draw(&PathElement::new(vec![(345, y - 8), (345, y + 8)], band.stroke_width(3))).map_err(|e| e.to_string())?;
    strip.draw(&Text::new("published, with the tolerance band", (368, y - 8), font.clone())).map_err(|e| e.to_string())?;
    for (x, c, label) in [(640, RGBColor(44, 160, 44), "flexcut, within the tolerance"), (880, RGBColor(214, 39, 40), "flexcut, outside it")] {
        strip.draw(&Circle::new((x, y), 6, c.filled())).map_err(|e| e.to_string())?;
        strip.draw(&Text::new(label, (x + 12, y - 8), font.clone())).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_comparison<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, unit: &str, items: &[Comparison], label_px: u32) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let hi = items.iter().map(|c| c.published.max(0.0) + c.tolerance * c.published.abs()).chain(items.iter().map(|c| c.computed)).fold(0.0, f64::max);
    let lo = items.iter().map(|c| c.published.min(0.0) - c.tolerance * c.published.abs()).chain(items.iter().map(|c| c.computed)).fold(0.0, f64::min) * 1.1;
    let hi = hi * 1.1;
    let n = items.len().max(1);
    // the legend in a strip below the chart, where it covers no value
    let (_, height) = root.dim_in_pixel();
    let (root, strip) = root.split_vertically(height.saturating_sub(40));
    legend_strip(&strip)?;
    // one row per quantity, the first at the top, the labels at the left where they have room
    let mut chart = ChartBuilder::on(&root).caption(title, ("sans-serif", 20)).margin(12).x_label_area_size(50).y_label_area_size(label_px).build_cartesian_2d(lo..hi.max(lo + 1e-300), -0.5f64..(n as f64 - 0.5)).map_err(|e| e.to_string())?;
    let labels: Vec<String> = items.iter().map(|c| c.label.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n.min(60))
        .y_label_formatter(&|y| {
            let i = y.round();
            let k = n as f64 - 1.0 - i;
            if (y - i).abs() < 1e-6 && k >= 0.0 && (k as usize) < labels.len() { labels[k as usize].clone() } else { String::new() }
        })
        .x_desc(unit)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    let band = RGBColor(31, 119, 180);
    let (green, red) = (RGBColor(44, 160, 44), RGBColor(214, 39, 40));
    for (i, c) in items.iter().enumerate() {
        let y = (n - 1 - i) as f64;
        let (a, b) = (c.published * (1.0 - c.tolerance), c.published * (1.0 + c.tolerance));
        chart.draw_series(std::iter::once(Rectangle::new([(a.min(b), y - 0.3), (a.max(b), y + 0.3)], band.mix(0.25).filled()))).map_err(|e| e.to_string())?;
        chart.draw_series(std::iter::once(PathElement::new(vec![(c.published, y - 0.3), (c.published, y + 0.3)], band.stroke_width(3)))).map_err(|e| e.to_string())?;
        let ok = (c.computed - c.published).abs() <= c.tolerance * c.published.abs();
        chart.draw_series(std::iter::once(Circle::new((c.computed, y), 7, if ok { green } else { red }.filled()))).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Published values (line) with their tolerance band (shaded) and flexcut's values (dots:
/// green inside the band, red outside), one row per quantity with its label, a legend, the
/// values in `unit`; PNG and SVG (1200 x 600, taller for many rows, wider for long labels).
pub fn comparison(stem: &Path, title: &str, unit: &str, items: &[Comparison]) -> Result<Vec<PathBuf>, PostError> {
    // 36 px per row, so that labels never overlap; the label area as wide as the longest
    // label (about 7.5 px a character at 14 px), the chart 900 px beside it
    let h = (190 + 36 * items.len() as u32).max(600);
    let longest = items.iter().map(|c| c.label.chars().count()).max().unwrap_or(0);
    let label_px = ((longest as f64 * 7.5) as u32 + 24).clamp(300, 900);
    let w = 900 + label_px;
    both(stem, &|p, png| {
        if png { draw_comparison(BitMapBackend::new(p, (w, h)).into_drawing_area(), title, unit, items, label_px) } else { draw_comparison(SVGBackend::new(p, (w, h)).into_drawing_area(), title, unit, items, label_px) }
    })
}

/// A tick label that stays short: 1.8e9 rather than 1800000000.0.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) { format!("{v:.2e}") } else { format!("{}", (v * 1e6).round() / 1e6) }
}

/// A labelled point of a scatter plot (e.g. a chosen design on a Pareto front).
#[derive(Debug, Clone)]
pub struct Label {
    /// abscissa
    pub x: f64,
    /// ordinate
    pub y: f64,
    /// the text next to it
    pub text: String,
}

fn draw_scatter<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, xl: &str, yl: &str, series: &[Series], grey_last: bool, labels: &[Label]) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (x0, x1) = range(series.iter().flat_map(|s| s.x.iter().copied()), false);
    let (y0, y1) = range(series.iter().flat_map(|s| s.y.iter().copied()), false);
    let mut chart = ChartBuilder::on(&root).caption(title, ("sans-serif", 20)).margin(12).x_label_area_size(40).y_label_area_size(90).build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc(xl).y_desc(yl).label_style(("sans-serif", 14)).x_label_formatter(&|v| tick(*v)).y_label_formatter(&|v| tick(*v)).draw().map_err(|e| e.to_string())?;
    let coloured = if grey_last { series.len().saturating_sub(1) } else { series.len() };
    let n = coloured.max(2);
    for (i, s) in series.iter().enumerate() {
        // red (first) through yellow and green to blue (last)
        let t = i as f64 / (n - 1) as f64;
        let stops = [(214.0, 39.0, 40.0), (240.0, 200.0, 30.0), (44.0, 160.0, 44.0), (31.0, 119.0, 180.0)];
        let x = t * 3.0;
        let k = (x.floor() as usize).min(2);
        let u = x - k as f64;
        let c = if i >= coloured { RGBColor(160, 160, 160) } else { RGBColor((stops[k].0 * (1.0 - u) + stops[k + 1].0 * u) as u8, (stops[k].1 * (1.0 - u) + stops[k + 1].1 * u) as u8, (stops[k].2 * (1.0 - u) + stops[k + 1].2 * u) as u8) };
        let pts: Vec<(f64, f64)> = s.x.iter().zip(&s.y).filter(|(x, y)| x.is_finite() && y.is_finite()).map(|(x, y)| (*x, *y)).collect();
        // a few hundred points (a design study) drawn larger than a life map's thousands of nodes
        let r = if !labels.is_empty() || series.iter().map(|s| s.x.len()).sum::<usize>() < 500 { 4 } else { 2 };
        chart.draw_series(pts.into_iter().map(|p| Circle::new(p, r, c.filled()))).map_err(|e| e.to_string())?.label(s.label.clone()).legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
    }
    for l in labels.iter().filter(|l| l.x.is_finite() && l.y.is_finite()) {
        chart.draw_series(std::iter::once(Circle::new((l.x, l.y), 8, BLACK.stroke_width(2)))).map_err(|e| e.to_string())?;
        // a label in the right third of the plot is written to the left of its point
        let right = l.x > x0 + 0.66 * (x1 - x0);
        let (text, h) = if right { (format!("{}  ", l.text.trim()), HPos::Right) } else { (l.text.clone(), HPos::Left) };
        let style = ("sans-serif", 15).into_font().color(&BLACK).pos(Pos::new(h, VPos::Center));
        chart.draw_series(std::iter::once(Text::new(text, (l.x, l.y), style))).map_err(|e| e.to_string())?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// A scatter plot, one colour per series from red (first) to blue (last), e.g. life decades
/// of a fatigue life map, the last series grey with `grey_last` (e.g. "no damage"); PNG
/// (1200 x 800) and SVG.
pub fn scatter(stem: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], grey_last: bool) -> Result<Vec<PathBuf>, PostError> {
    labelled_scatter(stem, title, x_label, y_label, series, grey_last, &[])
}

/// A scatter plot as [`scatter`] draws it, with some points ringed and labelled (e.g. a design
/// study's Pareto front with its chosen designs); PNG (1200 x 800) and SVG.
pub fn labelled_scatter(stem: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], grey_last: bool, labels: &[Label]) -> Result<Vec<PathBuf>, PostError> {
    both(stem, &|p, png| {
        if png { draw_scatter(BitMapBackend::new(p, (1200, 800)).into_drawing_area(), title, x_label, y_label, series, grey_last, labels) } else { draw_scatter(SVGBackend::new(p, (1200, 800)).into_drawing_area(), title, x_label, y_label, series, grey_last, labels) }
    })
}

fn draw_bars<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, x_label: &str, labels: &[String], values: &[f64], log_x: bool) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let n = values.len().max(1);
    let (x0, x1) = range(values.iter().copied().chain(std::iter::once(if log_x { f64::NAN } else { 0.0 })), log_x);
    let mut b = ChartBuilder::on(&root);
    b.caption(title, ("sans-serif", 20)).margin(12).x_label_area_size(40).y_label_area_size(220);
    // horizontal bars, the first label at the top, so that the labels stay readable
    macro_rules! body {
        ($chart:expr, $base:expr) => {{
            let mut chart = $chart;
            let labels = labels.to_vec();
            let n = labels.len();
            chart
                .configure_mesh()
                .disable_y_mesh()
                .y_labels(n.min(60))
                .y_label_formatter(&|y| {
                    let i = y.round();
                    if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n { labels[n - 1 - i as usize].clone() } else { String::new() }
                })
                .x_desc(x_label)
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(|e| e.to_string())?;
            let c = RGBColor(31, 119, 180);
            chart
                .draw_series(values.iter().enumerate().filter(|(_, v)| v.is_finite() && (!log_x || **v > 0.0)).map(|(i, v)| {
                    let y = (n - 1 - i) as f64;
                    Rectangle::new([($base, y - 0.35), (*v, y + 0.35)], c.filled())
                }))
                .map_err(|e| e.to_string())?;
        }};
    }
    if log_x {
        body!(b.build_cartesian_2d((x0..x1).log_scale(), -0.5f64..(n as f64 - 0.5)).map_err(|e| e.to_string())?, x0);
    } else {
        body!(b.build_cartesian_2d(x0.min(0.0)..x1, -0.5f64..(n as f64 - 0.5)).map_err(|e| e.to_string())?, 0.0);
    }
    root.present().map_err(|e| e.to_string())
}

/// A horizontal bar chart (one bar per label, the first at the top), e.g. a mode table:
/// frequency per mode labelled with the body that carries its energy; PNG and SVG, 1000 wide
/// and 24 px per bar high.
pub fn bars(stem: &Path, title: &str, x_label: &str, labels: &[String], values: &[f64], log_x: bool) -> Result<Vec<PathBuf>, PostError> {
    let h = (120 + 24 * values.len()).clamp(300, 2400) as u32;
    both(stem, &|p, png| {
        if png { draw_bars(BitMapBackend::new(p, (1000, h)).into_drawing_area(), title, x_label, labels, values, log_x) } else { draw_bars(SVGBackend::new(p, (1000, h)).into_drawing_area(), title, x_label, labels, values, log_x) }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trace that ends high on the right leaves the legend another corner; an empty plot
    /// keeps it upper right.
    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        let rising = Series { label: String::new(), x: (0..=10).map(f64::from).collect(), y: (0..=10).map(f64::from).collect() };
        let at = emptiest_corner(std::iter::once(&rising), (0.0, 10.0), (0.0, 10.0));
        assert!(matches!(at, SeriesLabelPosition::UpperLeft), "{at:?}");
        let none = emptiest_corner(std::iter::empty(), (0.0, 1.0), (0.0, 1.0));
        assert!(matches!(none, SeriesLabelPosition::UpperRight), "{none:?}");
    }
}
