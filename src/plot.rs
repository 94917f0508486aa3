//! SVG line plots (plotters, SVG backend only: it writes text as `<text>` elements, so no system
//! font library is needed).

use crate::error::{Error, Result};
use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
use plotters::style::Palette as _;

/// One curve: its legend label and `(x, y)` points.
pub type Curve = (String, Vec<(f64, f64)>);

/// Axis scaling of a plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear axis.
    Linear,
    /// Logarithmic axis (points with a non-positive coordinate are dropped).
    Log,
}

/// Title, axis labels and scales of a plot.
#[derive(Debug, Clone)]
pub struct PlotSpec<'a> {
    /// Caption.
    pub title: &'a str,
    /// x axis label with unit.
    pub x_label: &'a str,
    /// y axis label with unit.
    pub y_label: &'a str,
    /// x axis scale.
    pub x_scale: Scale,
    /// y axis scale.
    pub y_scale: Scale,
}

fn range(vals: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return match scale {
            Scale::Log => (1.0, 10.0),
            Scale::Linear if lo.is_finite() => (lo - 1.0, lo + 1.0),
            Scale::Linear => (0.0, 1.0),
        };
    }
    match scale {
        Scale::Log => (lo / 1.1, hi * 1.1),
        Scale::Linear => {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
    }
}

/// Colours of the curves: distinct hues, or one sequential map for an ordered family (times).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Palette {
    /// Distinct hues (Palette99).
    Categorical,
    /// Viridis from dark to light in curve order, for curves ordered by a quantity (time).
    Sequential,
}

fn colour(palette: Palette, k: usize, n: usize) -> RGBAColor {
    match palette {
        Palette::Categorical => Palette99::pick(k).to_rgba(),
        Palette::Sequential => {
            // Viridis at 0 ... 0.9 (the last tenth is too light on white).
            let t = if n > 1 {
                0.9 * k as f64 / (n - 1) as f64
            } else {
                0.0
            };
            let c = ViridisRGB.get_color_normalized(t as f32, 0.0, 1.0);
            c.to_rgba()
        }
    }
}

/// Tick positions of a log axis over `[lo, hi]` that spans less than a decade and a half, where
/// the axis's own decade ticks would leave it bare: 3 to 8 round values inside the range.
fn short_log_ticks(lo: f64, hi: f64) -> Option<Vec<f64>> {
    if !(lo > 0.0 && hi > lo) || hi / lo >= 30.0 {
        return None;
    }
    let span = hi - lo;
    let mut step = 10f64.powf((span / 5.0).log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if span / (m * step) <= 8.0 {
            step *= m;
            break;
        }
    }
    let ticks: Vec<f64> = ((lo / step).ceil() as i64..=(hi / step).floor() as i64)
        .map(|i| i as f64 * step)
        .filter(|&v| v > 0.0)
        .collect();
    (ticks.len() >= 2).then_some(ticks)
}

/// Width of the plot (px) and of the legend column to its right.
const PLOT_W: u32 = 760;
const LEGEND_W: u32 = 220;
const HEIGHT: u32 = 500;

/// Renders the curves to an SVG document.
pub fn line_plot_svg(spec: &PlotSpec, curves: &[Curve]) -> Result<String> {
    lines_and_points_svg(spec, curves, &[])
}

/// Renders `curves` as lines and `points` as circles (the same colour for the same index, e.g.
/// a fitted curve and the samples it was fitted to) to an SVG document.
pub fn lines_and_points_svg(spec: &PlotSpec, curves: &[Curve], points: &[Curve]) -> Result<String> {
    plot_svg(spec, curves, points, Palette::Categorical)
}

/// Renders `curves` (lines) and `points` (circles) with `palette`. A line is broken where a
/// point cannot be drawn (not finite, or not positive on a log axis), so an empty histogram bin
/// on a log axis leaves a gap rather than a line across it. The legend sits in a column to the
/// right of the data, never over it.
pub fn plot_svg(
    spec: &PlotSpec,
    curves: &[Curve],
    points: &[Curve],
    palette: Palette,
) -> Result<String> {
    let keep = |&(x, y): &(f64, f64)| {
        x.is_finite()
            && y.is_finite()
            && (spec.x_scale == Scale::Linear || x > 0.0)
            && (spec.y_scale == Scale::Linear || y > 0.0)
    };
    let xr = range(
        curves
            .iter()
            .chain(points)
            .flat_map(|c| c.1.iter().filter(|p| keep(p)).map(|p| p.0)),
        spec.x_scale,
    );
    let yr = range(
        curves
            .iter()
            .chain(points)
            .flat_map(|c| c.1.iter().filter(|p| keep(p)).map(|p| p.1)),
        spec.y_scale,
    );
    let labels: Vec<&str> = curves
        .iter()
        .map(|c| c.0.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let legend_w = if labels.is_empty() { 0 } else { LEGEND_W };
    let n = curves.len().max(points.len());
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (PLOT_W + legend_w, HEIGHT)).into_drawing_area();
        let err = |e: &dyn std::fmt::Display| Error::Internal(format!("plot: {e}"));
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (area, legend) = root.split_horizontally(PLOT_W);
        let mut builder = ChartBuilder::on(&area);
        builder
            .caption(spec.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70);
        // The scale combinations have different coordinate types in plotters.
        macro_rules! draw {
            ($x:expr, $y:expr) => {{
                let mut chart = builder.build_cartesian_2d($x, $y).map_err(|e| err(&e))?;
                chart
                    .configure_mesh()
                    .x_desc(spec.x_label)
                    .y_desc(spec.y_label)
                    .x_label_formatter(&tick_label)
                    .y_label_formatter(&tick_label)
                    .draw()
                    .map_err(|e| err(&e))?;
                for (k, (_, pts)) in curves.iter().enumerate() {
                    let color = colour(palette, k, n);
                    for run in pts.split(|p| !keep(p)).filter(|r| !r.is_empty()) {
                        chart
                            .draw_series(LineSeries::new(
                                run.iter().copied(),
                                color.stroke_width(2),
                            ))
                            .map_err(|e| err(&e))?;
                    }
                }
                for (k, (_, pts)) in points.iter().enumerate() {
                    let color = colour(palette, k, n);
                    chart
                        .draw_series(
                            pts.iter()
                                .copied()
                                .filter(keep)
                                .map(|p| Circle::new(p, 4, color.filled())),
                        )
                        .map_err(|e| err(&e))?;
                }
            }};
        }
        let lin = |r: (f64, f64)| -> RangedCoordf64 { (r.0..r.1).into() };
        let (xt, yt) = (short_log_ticks(xr.0, xr.1), short_log_ticks(yr.0, yr.1));
        match (spec.x_scale, spec.y_scale) {
            (Scale::Linear, Scale::Linear) => draw!(lin(xr), lin(yr)),
            (Scale::Log, Scale::Linear) => match xt {
                Some(t) => draw!((xr.0..xr.1).log_scale().with_key_points(t), lin(yr)),
                None => draw!((xr.0..xr.1).log_scale(), lin(yr)),
            },
            (Scale::Linear, Scale::Log) => match yt {
                Some(t) => draw!(lin(xr), (yr.0..yr.1).log_scale().with_key_points(t)),
                None => draw!(lin(xr), (yr.0..yr.1).log_scale()),
            },
            (Scale::Log, Scale::Log) => match (xt, yt) {
                (Some(a), Some(b)) => draw!(
                    (xr.0..xr.1).log_scale().with_key_points(a),
                    (yr.0..yr.1).log_scale().with_key_points(b)
                ),
                (Some(a), None) => draw!(
                    (xr.0..xr.1).log_scale().with_key_points(a),
                    (yr.0..yr.1).log_scale()
                ),
                (None, Some(b)) => draw!(
                    (xr.0..xr.1).log_scale(),
                    (yr.0..yr.1).log_scale().with_key_points(b)
                ),
                (None, None) => draw!((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()),
            },
        }
        for (k, (label, _)) in curves.iter().enumerate() {
            if label.is_empty() {
                continue;
            }
            let y = 50 + 22 * k as i32;
            let color = colour(palette, k, n);
            legend
                .draw(&PathElement::new(
                    vec![(8, y), (32, y)],
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
            legend
                .draw(&Text::new(
                    label.clone(),
                    (40, y - 7),
                    ("sans-serif", 13).into_font(),
                ))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// A histogram as a step curve: `(lo, hi, value)` per bin becomes the bin's two edges at its
/// value; a bin whose value is not drawable (zero on a log axis) leaves a gap.
pub fn step_curve(bins: impl IntoIterator<Item = (f64, f64, f64)>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (lo, hi, v) in bins {
        out.push((lo, v));
        out.push((hi, v));
    }
    out
}

/// A tick label without float noise: up to four significant digits, in exponent form outside
/// [1e-3, 1e4) (log axes put ticks at values like 9.9999999e-11 otherwise).
pub fn tick_label(v: &f64) -> String {
    let v = *v;
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            &s
        };
        return s.to_string();
    }
    let s = format!("{v:.3e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_no_float_noise() {
        assert_eq!(tick_label(&9.99999999999e-11), "1e-10");
        assert_eq!(tick_label(&2.5e-7), "2.5e-7");
        assert_eq!(tick_label(&0.25), "0.25");
        assert_eq!(tick_label(&1000.0), "1000");
        assert_eq!(tick_label(&0.0), "0");
        assert_eq!(tick_label(&-3.0e5), "-3e5");
        // Four significant digits, not four decimals.
        assert_eq!(tick_label(&1882.2472), "1882");
        assert_eq!(tick_label(&9.43921), "9.439");
        assert_eq!(tick_label(&0.0979036), "0.0979");
        assert_eq!(tick_label(&2.00383), "2.004");
        assert_eq!(tick_label(&3600.0), "3600");
        assert_eq!(tick_label(&1.23456e-7), "1.235e-7");
    }

    #[test]
    fn renders_every_scale_with_text_labels() {
        let c = vec![(
            "C(r)".to_string(),
            vec![(1.0, 0.1), (10.0, 0.5), (100.0, 2.0)],
        )];
        for (xs, ys) in [
            (Scale::Linear, Scale::Linear),
            (Scale::Log, Scale::Log),
            (Scale::Log, Scale::Linear),
        ] {
            let spec = PlotSpec {
                title: "t",
                x_label: "r/a",
                y_label: "pairs",
                x_scale: xs,
                y_scale: ys,
            };
            let svg = line_plot_svg(&spec, &c).unwrap();
            assert!(
                svg.starts_with("<svg") && svg.contains("<polyline"),
                "{xs:?} {ys:?}"
            );
            assert!(svg.contains("C(r)") && svg.contains("<text"));
        }
    }

    #[test]
    fn empty_and_degenerate_input_still_renders() {
        let spec = PlotSpec {
            title: "t",
            x_label: "x",
            y_label: "y",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        };
        assert!(line_plot_svg(&spec, &[]).is_ok());
        assert!(line_plot_svg(&spec, &[("one".into(), vec![(1.0, 1.0)])]).is_ok());
    }
}
