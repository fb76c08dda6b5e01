//! SVG figures of trajectories (plotters, SVG backend: no system fonts or C libraries).

use plotters::prelude::*;
use std::path::Path;

/// One panel: a title and named series over a shared time axis.
pub struct Panel<'a> {
    pub title: &'a str,
    pub series: Vec<(&'a str, &'a [f64])>,
    /// Show only `from ≤ t ≤ to` (a zoom); `None`: the whole run.
    pub range: Option<(f64, f64)>,
    /// Logarithmic y axis of `|value|` (values ≤ 1e-12 are drawn at 1e-12).
    pub log_abs: bool,
}

impl<'a> Panel<'a> {
    pub fn new(title: &'a str, series: Vec<(&'a str, &'a [f64])>) -> Panel<'a> {
        Panel {
            title,
            series,
            range: None,
            log_abs: false,
        }
    }

    pub fn zoom(mut self, from: f64, to: f64) -> Self {
        self.range = Some((from, to));
        self
    }

    pub fn log_abs(mut self) -> Self {
        self.log_abs = true;
        self
    }
}

/// A named straight segment `(name, from, to)`.
pub type Segment = (String, (f64, f64), (f64, f64));

/// A phase-plane panel: named `(x, y)` curves and straight reference lines.
pub struct XyPanel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// `(name, x, y)`; an empty name is drawn without a legend entry.
    pub curves: Vec<(String, &'a [f64], &'a [f64])>,
    /// `(name, from, to)` reference segments, e.g. the sliding surface.
    pub lines: Vec<Segment>,
    /// Draw every `stride`-th point only (large grids).
    pub stride: usize,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The font size, at most `preferred` px, at which `text` fits in `width` px: plotters
/// draws a title on one line and clips what does not fit. Sans-serif glyphs average
/// below 0.6 em.
fn fitted(text: &str, width: u32, preferred: u32) -> u32 {
    let chars = text.chars().count().max(1) as f64;
    let fits = (width as f64 * 0.95 / (0.6 * chars)).floor() as u32;
    fits.clamp(9, preferred)
}

/// Stacked panels sharing the time axis, written as SVG (to a temporary name, renamed into
/// place when complete).
pub fn time_panels<'a>(
    path: &Path,
    title: &str,
    time: &[f64],
    panels: &[Panel<'a>],
) -> Result<(), String> {
    write_via_temporary(path, |temporary| {
        draw_time_panels(temporary, path, title, time, panels)
    })
}

/// [`crate::files::write_via_temporary`] with the error as a message naming `path`.
fn write_via_temporary(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    struct Message(String);
    impl From<std::io::Error> for Message {
        fn from(e: std::io::Error) -> Message {
            Message(e.to_string())
        }
    }
    crate::files::write_via_temporary(path, |temporary| draw(temporary).map_err(Message)).map_err(
        |Message(e)| {
            if e.starts_with("cannot draw") {
                e
            } else {
                format!("cannot write {}: {e}", path.display())
            }
        },
    )
}

fn draw_time_panels<'a>(
    target: &Path,
    path: &Path,
    title: &str,
    time: &[f64],
    panels: &[Panel<'a>],
) -> Result<(), String> {
    let (width, height) = (900, 40 + 220 * panels.len() as u32);
    let root = SVGBackend::new(target, (width, height)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", fitted(title, width, 22)))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    for (area, panel) in areas.iter().zip(panels) {
        let (from, to) = panel.range.unwrap_or((t0, t1));
        let first = time.partition_point(|&t| t < from);
        let end = time.partition_point(|&t| t <= to).max(first);
        let t = &time[first..end];
        let shown = |v: &'a [f64]| -> Vec<f64> {
            v[first..end.min(v.len())]
                .iter()
                .map(|v| {
                    if panel.log_abs {
                        v.abs().max(1e-12)
                    } else {
                        *v
                    }
                })
                .collect()
        };
        let series: Vec<(&str, Vec<f64>)> =
            panel.series.iter().map(|(n, v)| (*n, shown(v))).collect();
        let (mut lo, mut hi) = series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = if panel.log_abs {
                (1e-12, 1.0)
            } else {
                (-1.0, 1.0)
            };
        }
        let caption = if panel.range.is_some() {
            format!("{} (zoom {from} s to {to} s)", panel.title)
        } else {
            panel.title.to_string()
        };
        let size = fitted(&caption, width, 16);
        let frame = Frame {
            x_label: 30,
            y_label: 60,
        };
        let mut builder = ChartBuilder::on(area);
        frame
            .configure(&mut builder)
            .caption(caption, ("sans-serif", size));
        // The y axis, and where a value lies on it (0 at the bottom, 1 at the top).
        let (ylo, yhi) = if panel.log_abs {
            (lo, if hi <= lo { lo * 10.0 } else { hi * 1.5 })
        } else {
            let pad = ((hi - lo) * 0.05).max(1e-12);
            (lo - pad, hi + pad)
        };
        let axis = |v: f64| if panel.log_abs { v.log10() } else { v };
        let (alo, ahi) = (axis(ylo), axis(yhi));
        let span = (to - from).max(f64::MIN_POSITIVE);
        let polylines: Vec<Vec<(f64, f64)>> = series
            .iter()
            .map(|(_, v)| {
                t.iter()
                    .zip(v)
                    .map(|(t, v)| ((t - from) / span, (axis(*v) - alo) / (ahi - alo)))
                    .collect()
            })
            .collect();
        let labels: Vec<String> = series
            .iter()
            .map(|(name, _)| {
                if panel.log_abs {
                    format!("|{name}|")
                } else {
                    name.to_string()
                }
            })
            .collect();
        let names: Vec<&str> = labels.iter().map(String::as_str).collect();
        let plot = frame.plotting_area(area.dim_in_pixel(), size);
        let place = legend_place(legend_box(&names), plot, &polylines);
        let top = stretched(alo, ahi, place.headroom);
        if panel.log_abs {
            let mut chart = builder
                .build_cartesian_2d(from..to, (ylo..10f64.powf(top)).log_scale())
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| err(&e))?;
            draw_lines(&mut chart, t, &series, &labels, place).map_err(|e| err(&e))?;
        } else {
            let mut chart = builder
                .build_cartesian_2d(from..to, ylo..top)
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| err(&e))?;
            draw_lines(&mut chart, t, &series, &labels, place).map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The named series of one panel against time, with a legend.
fn draw_lines<'a, Y>(
    chart: &mut ChartContext<
        'a,
        SVGBackend<'a>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, Y>,
    >,
    t: &[f64],
    series: &[(&str, Vec<f64>)],
    labels: &[String],
    place: LegendPlace,
) -> Result<(), DrawingAreaErrorKind<std::io::Error>>
where
    Y: Ranged<ValueType = f64>,
{
    for (i, ((_, values), label)) in series.iter().zip(labels).enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(values.iter().copied()),
                color.stroke_width(1),
            ))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    chart
        .configure_series_labels()
        .position(place.position())
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
}

/// Phase-plane panels in a grid of `columns` columns, written as SVG (to a temporary name,
/// renamed into place when complete).
pub fn xy_panels(
    path: &Path,
    title: &str,
    panels: &[XyPanel],
    columns: usize,
) -> Result<(), String> {
    write_via_temporary(path, |temporary| {
        draw_xy_panels(temporary, path, title, panels, columns)
    })
}

fn draw_xy_panels(
    target: &Path,
    path: &Path,
    title: &str,
    panels: &[XyPanel],
    columns: usize,
) -> Result<(), String> {
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let width = 520 * columns as u32;
    let root = SVGBackend::new(target, (width, 40 + 480 * rows as u32)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", fitted(title, width, 22)))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((rows, columns));
    for (area, panel) in areas.iter().zip(panels) {
        let points = panel
            .curves
            .iter()
            .flat_map(|(_, x, y)| x.iter().zip(y.iter()))
            .map(|(x, y)| (*x, *y))
            .chain(panel.lines.iter().flat_map(|(_, a, b)| [*a, *b]))
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in points {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        if !(x0.is_finite() && y0.is_finite()) {
            (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
        }
        let (px, py) = (((x1 - x0) * 0.05).max(1e-12), ((y1 - y0) * 0.05).max(1e-12));
        let (ax0, ax1, ay0, mut ay1) = (x0 - px, x1 + px, y0 - py, y1 + py);
        let stride = panel.stride.max(1);
        let names: Vec<&str> = panel
            .curves
            .iter()
            .map(|(name, _, _)| name.as_str())
            .chain(panel.lines.iter().map(|(name, _, _)| name.as_str()))
            .filter(|name| !name.is_empty())
            .collect();
        let fraction = |(x, y): (f64, f64)| ((x - ax0) / (ax1 - ax0), (y - ay0) / (ay1 - ay0));
        let polylines: Vec<Vec<(f64, f64)>> = panel
            .curves
            .iter()
            .map(|(_, x, y)| {
                x.iter()
                    .zip(y.iter())
                    .step_by(stride)
                    .map(|(x, y)| fraction((*x, *y)))
                    .collect()
            })
            .chain(
                panel
                    .lines
                    .iter()
                    .map(|(_, a, b)| vec![fraction(*a), fraction(*b)]),
            )
            .collect();
        let size = fitted(panel.title, 520, 16);
        let frame = Frame {
            x_label: 35,
            y_label: 50,
        };
        let plot = frame.plotting_area(area.dim_in_pixel(), size);
        let place = legend_place(legend_box(&names), plot, &polylines);
        ay1 = stretched(ay0, ay1, place.headroom);
        let mut builder = ChartBuilder::on(area);
        let mut chart = frame
            .configure(&mut builder)
            .caption(panel.title, ("sans-serif", size))
            .build_cartesian_2d(ax0..ax1, ay0..ay1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        let mut legend = false;
        for (i, (name, x, y)) in panel.curves.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let n = x.len().min(y.len());
            let curve = (0..n)
                .step_by(stride)
                .chain((n > 0 && (n - 1) % stride != 0).then_some(n - 1))
                .map(|k| (x[k], y[k]));
            let drawn = chart
                .draw_series(LineSeries::new(curve, color.stroke_width(1)))
                .map_err(|e| err(&e))?;
            if !name.is_empty() {
                legend = true;
                drawn
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
            }
            if n > 0 {
                chart
                    .draw_series([Circle::new((x[0], y[0]), 2, color.filled())])
                    .map_err(|e| err(&e))?;
            }
        }
        for (name, a, b) in &panel.lines {
            let drawn = chart
                .draw_series(LineSeries::new([*a, *b], BLACK.stroke_width(1)))
                .map_err(|e| err(&e))?;
            if !name.is_empty() {
                legend = true;
                drawn
                    .label(name.as_str())
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .position(place.position())
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// One histogram panel: named samples drawn as outlined step histograms over shared bins,
/// and optional vertical marks (e.g. a pass limit).
pub struct HistogramPanel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    /// `(name, values)`; non-finite values are left out (and counted in the legend).
    pub series: Vec<(String, &'a [f64])>,
    /// `(name, x)` vertical lines.
    pub marks: Vec<(String, f64)>,
}

/// Stacked histogram panels, written as SVG (to a temporary name, renamed into place).
pub fn histograms(
    path: &Path,
    title: &str,
    panels: &[HistogramPanel<'_>],
    bins: usize,
) -> Result<(), String> {
    write_via_temporary(path, |temporary| {
        draw_histograms(temporary, path, title, panels, bins.max(1))
    })
}

fn draw_histograms(
    target: &Path,
    path: &Path,
    title: &str,
    panels: &[HistogramPanel<'_>],
    bins: usize,
) -> Result<(), String> {
    let (width, height) = (900, 40 + 240 * panels.len().max(1) as u32);
    let root = SVGBackend::new(target, (width, height)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", fitted(title, width, 22)))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let finite = || {
            panel
                .series
                .iter()
                .flat_map(|(_, v)| v.iter().copied())
                .filter(|v| v.is_finite())
        };
        let marks = panel.marks.iter().map(|(_, x)| *x);
        let (mut lo, mut hi) = finite()
            .chain(marks)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (0.0, 1.0);
        }
        if hi <= lo {
            (lo, hi) = (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0));
        }
        let width_of_bin = (hi - lo) / bins as f64;
        let counts: Vec<Vec<usize>> = panel
            .series
            .iter()
            .map(|(_, values)| {
                let mut c = vec![0usize; bins];
                for v in values.iter().filter(|v| v.is_finite()) {
                    let k = (((v - lo) / width_of_bin) as usize).min(bins - 1);
                    c[k] += 1;
                }
                c
            })
            .collect();
        let top = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(panel.title, ("sans-serif", fitted(panel.title, width, 16)))
            .margin(8)
            .margin_right(24)
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc("runs")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, ((name, values), counts)) in panel.series.iter().zip(&counts).enumerate() {
            let color = COLORS[i % COLORS.len()];
            let left_out = values.iter().filter(|v| !v.is_finite()).count();
            let mut outline = vec![(lo, 0.0)];
            for (k, &c) in counts.iter().enumerate() {
                let x0 = lo + k as f64 * width_of_bin;
                outline.push((x0, c as f64));
                outline.push((x0 + width_of_bin, c as f64));
            }
            outline.push((hi, 0.0));
            let label = if left_out > 0 {
                format!("{name} ({} runs, {left_out} not finite)", values.len())
            } else {
                format!("{name} ({} runs)", values.len())
            };
            chart
                .draw_series(std::iter::once(PathElement::new(
                    outline,
                    color.stroke_width(2),
                )))
                .map_err(|e| err(&e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        }
        for (name, x) in &panel.marks {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(*x, 0.0), (*x, top)],
                    BLACK.stroke_width(1),
                )))
                .map_err(|e| err(&e))?
                .label(name.clone())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Where a panel's legend goes (an index into [`LEGEND_PLACES`]), and how much of the
/// panel's height (a fraction) is kept free above the data for it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LegendPlace {
    place: usize,
    headroom: f64,
}

/// The places tried, as `(column, row)` (0 left or top, 1 middle, 2 right or bottom);
/// plotters' default, the middle right, first (so a legend that covers nothing stays where
/// it always was).
const LEGEND_PLACES: [(u8, u8); 8] = [
    (2, 1),
    (2, 0),
    (0, 0),
    (2, 2),
    (0, 2),
    (0, 1),
    (1, 0),
    (1, 2),
];
/// The upper right: where the legend goes above the data.
const UPPER_RIGHT: usize = 1;

impl LegendPlace {
    fn position(self) -> SeriesLabelPosition {
        use SeriesLabelPosition::*;
        match LEGEND_PLACES[self.place] {
            (0, 0) => UpperLeft,
            (1, 0) => UpperMiddle,
            (2, 0) => UpperRight,
            (0, 1) => MiddleLeft,
            (1, 1) => MiddleMiddle,
            (0, 2) => LowerLeft,
            (1, 2) => LowerMiddle,
            (2, 2) => LowerRight,
            _ => MiddleRight,
        }
    }
}

/// A chart's margins and label areas, in pixels: set on its builder, and known before the
/// chart is built, so that the legend's place can be chosen for the plotting area it leaves.
struct Frame {
    x_label: u32,
    y_label: u32,
}

impl Frame {
    const MARGIN: u32 = 8;
    /// Room for the last tick label of the x axis, centred on the right edge.
    const MARGIN_RIGHT: u32 = 24;

    fn configure<'a, 'b, 'c, DB: DrawingBackend>(
        &self,
        builder: &'c mut ChartBuilder<'a, 'b, DB>,
    ) -> &'c mut ChartBuilder<'a, 'b, DB> {
        builder
            .margin(Self::MARGIN)
            .margin_right(Self::MARGIN_RIGHT)
            .x_label_area_size(self.x_label)
            .y_label_area_size(self.y_label)
    }

    /// The plotting area of a panel of `(width, height)` pixels under a caption in a font
    /// of `caption` pixels (plotters adds about 8 px below it).
    fn plotting_area(&self, (width, height): (u32, u32), caption: u32) -> (f64, f64) {
        (
            f64::from(width) - f64::from(Self::MARGIN + Self::MARGIN_RIGHT + self.y_label),
            f64::from(height) - f64::from(2 * Self::MARGIN + self.x_label + caption) - 8.0,
        )
    }
}

/// The legend's box for `names` in plotters' default label font, in pixels, as plotters
/// sizes it (text, the 30 px legend mark, a 10 px margin on each side).
fn legend_box(names: &[&str]) -> (f64, f64) {
    let font: TextStyle = ("sans-serif", 12).into_font().into();
    let mut text = MultiLineText::<_, &str>::new((0, 0), &font);
    for name in names {
        text.push_line(*name);
    }
    let (w, h) = text.estimate_dimension().unwrap_or((
        7 * names.iter().map(|n| n.chars().count()).max().unwrap_or(0) as i32,
        14 * names.len() as i32,
    ));
    (f64::from(w) + 30.0 + 20.0, f64::from(h) + 20.0)
}

/// The first of [`LEGEND_PLACES`] where a box of `size` pixels covers none of the drawn
/// points in a plotting area of `area` pixels (`curves`: polylines with coordinates as
/// fractions of the axes, 0 to 1 from the lower left). If every place covers some, the box
/// goes to the upper right above the data (the y axis stretched by its height), unless that
/// would take more than half the area: then the place that covers the fewest.
fn legend_place(size: (f64, f64), area: (f64, f64), curves: &[Vec<(f64, f64)>]) -> LegendPlace {
    let (w, h) = size;
    let (width, height) = area;
    // The box's upper left corner, as plotters lays it out.
    let corner = |place: usize| -> (f64, f64) {
        let (column, row) = LEGEND_PLACES[place];
        let at = |index: u8, extent: f64, size: f64| match index {
            0 => 5.0,
            1 => (extent - size) / 2.0,
            _ => extent - size - 5.0,
        };
        (at(column, width, w), at(row, height, h))
    };
    // Points 3 px apart along every segment, so that a line crossing a box is seen.
    let mut points = Vec::new();
    for curve in curves {
        let pixels: Vec<(f64, f64)> = curve
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| (x * width, (1.0 - y) * height))
            .collect();
        points.extend(pixels.first());
        for pair in pixels.windows(2) {
            let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
            let steps = ((x1 - x0).hypot(y1 - y0) / 3.0).ceil().clamp(1.0, 1e4) as usize;
            points.extend((1..=steps).map(|k| {
                let f = k as f64 / steps as f64;
                (x0 + f * (x1 - x0), y0 + f * (y1 - y0))
            }));
        }
    }
    let covered = |place: usize| {
        let (x, y) = corner(place);
        points
            .iter()
            .filter(|(px, py)| {
                *px >= x - 2.0 && *px <= x + w + 2.0 && *py >= y - 2.0 && *py <= y + h + 2.0
            })
            .count()
    };
    let counts: Vec<usize> = (0..LEGEND_PLACES.len()).map(covered).collect();
    if let Some(place) = counts.iter().position(|&c| c == 0) {
        return LegendPlace {
            place,
            headroom: 0.0,
        };
    }
    let headroom = (h + 10.0) / height;
    if headroom <= 0.5 {
        return LegendPlace {
            place: UPPER_RIGHT,
            headroom,
        };
    }
    let fewest = (0..LEGEND_PLACES.len())
        .min_by_key(|&k| counts[k])
        .unwrap_or(0);
    LegendPlace {
        place: fewest,
        headroom: 0.0,
    }
}

/// `hi` moved up so that `[lo, hi]` fills the lower `1 − headroom` of the axis.
fn stretched(lo: f64, hi: f64, headroom: f64) -> f64 {
    lo + (hi - lo) / (1.0 - headroom)
}

#[cfg(test)]
mod tests {
    use super::{LegendPlace, UPPER_RIGHT, fitted, legend_place};

    #[test]
    fn the_legend_goes_where_it_covers_no_line() {
        let (size, area) = ((120.0, 60.0), (400.0, 300.0));
        let free = |place| LegendPlace {
            place,
            headroom: 0.0,
        };
        // Nothing drawn: plotters' default, the middle right.
        assert_eq!(legend_place(size, area, &[]), free(0));
        // A line across the middle: a corner, the upper right first.
        let middle = vec![(0.0, 0.5), (1.0, 0.5)];
        assert_eq!(
            legend_place(size, area, std::slice::from_ref(&middle)),
            free(1)
        );
        // A diagonal from the lower left to the upper right as well: the upper left.
        let diagonal = vec![(0.0, 0.0), (1.0, 1.0)];
        assert_eq!(
            legend_place(size, area, &[middle.clone(), diagonal]),
            free(2)
        );
        // Lines everywhere: above the data, with the box's height (and 10 px) kept free.
        let grid: Vec<Vec<(f64, f64)>> = (0..=10)
            .map(|k| vec![(0.0, k as f64 / 10.0), (1.0, k as f64 / 10.0)])
            .collect();
        let place = legend_place(size, area, &grid);
        assert_eq!(place.place, UPPER_RIGHT);
        assert!((place.headroom - 70.0 / 300.0).abs() < 1e-12, "{place:?}");
        // A box taller than half the area is not given headroom: the place covering least.
        let place = legend_place((120.0, 200.0), area, &[middle]);
        assert_eq!(place.headroom, 0.0);
        // Non-finite points are left out, not counted.
        let place = legend_place(size, area, &[vec![(f64::NAN, 0.5), (f64::INFINITY, 0.5)]]);
        assert_eq!(place, free(0));
    }

    #[test]
    fn long_titles_get_a_smaller_font_that_fits() {
        assert_eq!(fitted("u(t)", 900, 16), 16);
        let long = "FSMC against SMC, boundary layer and super-twisting: u(t) at h = 1 ms, d = cos 2t + 0.9 sin 628t";
        let size = fitted(long, 520, 16);
        assert!(size < 16);
        assert!(0.6 * size as f64 * long.chars().count() as f64 <= 520.0);
        assert_eq!(fitted(&"x".repeat(10_000), 520, 16), 9, "a floor, never 0");
    }
}
