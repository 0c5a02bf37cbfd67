//! Plots for missions and training runs: trajectory maps, training curves, Pareto fronts.
//! Renders to SVG (hand-written, text escaped) and to PNG (own rasterizer with 3x3
//! supersampling, an embedded 5x9 bitmap font and a built-in PNG encoder), so it works on a
//! fresh machine with no fonts, libraries or external programs.
//!
//! A [`Chart`] is one pair of data-space axes with "nice" ticks, tick labels, axis labels, a
//! title, a legend (from the series' labels; items labelled alike share one entry; placed in
//! a free inside corner, else right of the plot) and optional equal aspect (for maps). It holds
//! line series (optionally dashed), filled bands (mean ± standard error), scatter points with
//! [`Marker`]s, polygons (an op region), circles in data units (swimmers, rescue radii),
//! horizontal/vertical reference lines (a baseline) and free text. A [`Figure`] lays several
//! charts out on a grid under a common title (e.g. Pareto fronts at 100/200/300 s).
//!
//! Non-finite values never panic: a line breaks at NaN/inf points, scatter points and polygon
//! vertices that are not finite are dropped, and a chart with no finite data renders empty
//! axes over `[0, 1]`. Errors ([`PlotError`]) are for impossible requests: a size outside
//! [`MIN_SIZE`]..=[`MAX_SIZE`], parallel slices of different lengths, an invalid explicit
//! range, and I/O failures (naming the path).
//!
//! # Trajectory map
//! ```
//! use missions::plot::{Chart, Color, Marker, Style};
//! let region = [(-10.0, -10.0), (120.0, -10.0), (120.0, -90.0), (-10.0, -90.0)];
//! let track: Vec<(f64, f64)> = (0..50).map(|i| (i as f64 * 2.0, -(i as f64) * 1.5)).collect();
//! let mut map = Chart::new("Mission 3: trajectories");
//! map.x_label("x (m)").y_label("y (m)").equal_aspect(true);
//! map.polygon(&region, Style::new(Color::GRAY).fill(Color::rgba(128, 128, 128, 30)).label("op region"));
//! map.line(&track, Style::new(Color::palette(0)).width(2.0).label("abe"));
//! map.scatter(&[track[49]], Style::new(Color::palette(0)).marker(Marker::Triangle).size(10.0));
//! map.circle((60.0, -40.0), 3.0, Style::new(Color::RED).fill(Color::rgba(214, 39, 40, 90)).label("swimmer"));
//! let svg = map.to_svg().unwrap();
//! assert!(svg.contains("Mission 3: trajectories"));
//! let png = map.to_png().unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! // map.save("run/trajectory_3") writes run/trajectory_3.svg and run/trajectory_3.png.
//! ```
//!
//! # Training curve
//! ```
//! use missions::plot::{Chart, Color, Style};
//! let gens: Vec<f64> = (0..30).map(f64::from).collect();
//! let mean: Vec<f64> = gens.iter().map(|g| 1.0 - (-g / 8.0).exp()).collect();
//! let stderr = vec![0.05; 30];
//! let mut c = Chart::new("Training curve");
//! c.x_label("generation").y_label("G (mean ± s.e.)");
//! c.line_band(&gens, &mean, &stderr, Style::new(Color::palette(0)).width(2.0).label("best team"))
//!     .unwrap();
//! c.hline(0.6, Style::new(Color::BLACK).dashed().label("FollowCOM baseline"));
//! assert!(c.to_svg().unwrap().contains("FollowCOM baseline"));
//! ```

mod font;
mod layout;
pub mod mission;
mod png;
mod raster;
mod svg;
mod ticks;

use std::path::{Path, PathBuf};

pub use layout::PlotArea;
pub use raster::RgbImage;

/// Smallest accepted chart/figure side, in pixels.
pub const MIN_SIZE: u32 = 64;
/// Largest accepted chart/figure side, in pixels.
pub const MAX_SIZE: u32 = 8192;

/// Plotting errors.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Width or height outside [`MIN_SIZE`]..=[`MAX_SIZE`].
    #[error("plot size {width}x{height} is outside {MIN_SIZE}..={MAX_SIZE} pixels per side")]
    BadSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// Parallel slices of different lengths.
    #[error("{what}: {first} x values but {second} y values")]
    LengthMismatch {
        /// Which call.
        what: &'static str,
        /// Length of the first slice.
        first: usize,
        /// Length of the mismatching slice.
        second: usize,
    },
    /// An explicit axis range that is not finite with lo < hi.
    #[error("invalid {axis} range [{lo}, {hi}]: need finite lo < hi")]
    BadRange {
        /// "x" or "y".
        axis: &'static str,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A figure without charts.
    #[error("figure \"{0}\" has no charts")]
    EmptyFigure(String),
    /// Writing an output file failed.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// An sRGB colour with alpha (255 = opaque).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
    /// Alpha (0 transparent ..= 255 opaque).
    pub a: u8,
}

impl Color {
    /// Opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self { r, g, b, a: 255 }
    }
    /// Colour with alpha.
    pub const fn rgba(r: u8, g: u8, b: u8, a: u8) -> Self {
        Self { r, g, b, a }
    }
    /// The same colour with another alpha.
    pub const fn with_alpha(self, a: u8) -> Self {
        Self { a, ..self }
    }
    /// Black.
    pub const BLACK: Self = Self::rgb(0, 0, 0);
    /// White.
    pub const WHITE: Self = Self::rgb(255, 255, 255);
    /// Mid grey.
    pub const GRAY: Self = Self::rgb(128, 128, 128);
    /// Light grey (grid lines).
    pub const LIGHT_GRAY: Self = Self::rgb(225, 225, 225);
    /// Red (palette 3).
    pub const RED: Self = Self::rgb(214, 39, 40);
    /// Blue (palette 0).
    pub const BLUE: Self = Self::rgb(31, 119, 180);
    /// Green (palette 2).
    pub const GREEN: Self = Self::rgb(44, 160, 44);
    /// Orange (palette 1).
    pub const ORANGE: Self = Self::rgb(255, 127, 14);

    /// The i-th colour of a 10-colour categorical palette (cycles).
    pub fn palette(i: usize) -> Self {
        const P: [Color; 10] = [
            Color::rgb(31, 119, 180),
            Color::rgb(255, 127, 14),
            Color::rgb(44, 160, 44),
            Color::rgb(214, 39, 40),
            Color::rgb(148, 103, 189),
            Color::rgb(140, 86, 75),
            Color::rgb(227, 119, 194),
            Color::rgb(127, 127, 127),
            Color::rgb(188, 189, 34),
            Color::rgb(23, 190, 207),
        ];
        P[i % P.len()]
    }

    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }
}

/// Scatter marker shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Marker {
    /// Filled disc.
    #[default]
    Circle,
    /// Filled square.
    Square,
    /// Filled diamond.
    Diamond,
    /// Filled upward triangle.
    Triangle,
    /// Diagonal cross (stroked).
    Cross,
    /// Plus sign (stroked).
    Plus,
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// Inside the first corner (top-right, top-left, bottom-right, bottom-left) where it
    /// covers no data, else right of the plot area.
    #[default]
    Auto,
    /// Right of the plot area (never covers data).
    Right,
    /// Inside the plot area, top-right corner.
    TopRight,
    /// Inside, top-left.
    TopLeft,
    /// Inside, bottom-right.
    BottomRight,
    /// Inside, bottom-left.
    BottomLeft,
    /// No legend.
    None,
}

/// Horizontal text alignment for [`Chart::text`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Anchor {
    /// Text starts at the point.
    #[default]
    Start,
    /// Text is centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

/// How an item is drawn: colour, stroke width (px), dash, fill, marker, legend label.
#[derive(Clone, Debug, PartialEq)]
pub struct Style {
    /// Stroke / marker / text colour.
    pub color: Color,
    /// Stroke width in pixels.
    pub width: f64,
    /// Dashed stroke.
    pub dashed: bool,
    /// Fill (polygons, circles, bands); bands default to the colour at alpha 64.
    pub fill: Option<Color>,
    /// Marker shape for scatter.
    pub marker: Marker,
    /// Marker size (px, full width).
    pub marker_size: f64,
    /// Legend label (items without one are not listed).
    pub label: Option<String>,
}

impl Style {
    /// Solid 1.5 px stroke of `color`, circle markers of 7 px, no fill, no label.
    pub fn new(color: Color) -> Self {
        Self {
            color,
            width: 1.5,
            dashed: false,
            fill: None,
            marker: Marker::Circle,
            marker_size: 7.0,
            label: None,
        }
    }
    /// Stroke width in pixels.
    pub fn width(mut self, w: f64) -> Self {
        self.width = w;
        self
    }
    /// Dashed stroke.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    /// Fill colour.
    pub fn fill(mut self, c: Color) -> Self {
        self.fill = Some(c);
        self
    }
    /// Marker shape.
    pub fn marker(mut self, m: Marker) -> Self {
        self.marker = m;
        self
    }
    /// Marker size in pixels.
    pub fn size(mut self, s: f64) -> Self {
        self.marker_size = s;
        self
    }
    /// Legend label.
    pub fn label(mut self, l: impl Into<String>) -> Self {
        self.label = Some(l.into());
        self
    }
}

#[derive(Clone, Debug)]
pub(crate) enum Item {
    Line {
        pts: Vec<(f64, f64)>,
        style: Style,
    },
    Band {
        xs: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        style: Style,
    },
    Scatter {
        pts: Vec<(f64, f64)>,
        style: Style,
    },
    Polygon {
        pts: Vec<(f64, f64)>,
        style: Style,
    },
    Circle {
        center: (f64, f64),
        radius: f64,
        style: Style,
    },
    HLine {
        y: f64,
        style: Style,
    },
    VLine {
        x: f64,
        style: Style,
    },
    Text {
        at: (f64, f64),
        text: String,
        anchor: Anchor,
        style: Style,
    },
    /// A label of a data point, placed at draw time where it overprints no other label
    /// and no marker (with a leader line when moved away from its point).
    PointLabel {
        at: (f64, f64),
        text: String,
        style: Style,
    },
}

/// One set of axes. See the [module docs](self) for examples.
#[derive(Clone, Debug)]
pub struct Chart {
    pub(crate) title: String,
    pub(crate) x_label: String,
    pub(crate) y_label: String,
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) equal_aspect: bool,
    pub(crate) x_range: Option<(f64, f64)>,
    pub(crate) y_range: Option<(f64, f64)>,
    pub(crate) grid: bool,
    pub(crate) legend: LegendPos,
    pub(crate) text_scale: u32,
    pub(crate) integer_x: bool,
    pub(crate) items: Vec<Item>,
}

impl Chart {
    /// An empty 900x600 chart with a title, grid on, legend placed automatically.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            width: 900,
            height: 600,
            equal_aspect: false,
            x_range: None,
            y_range: None,
            grid: true,
            legend: LegendPos::Auto,
            text_scale: 2,
            integer_x: false,
            items: Vec::new(),
        }
    }
    /// X axis label.
    pub fn x_label(&mut self, l: impl Into<String>) -> &mut Self {
        self.x_label = l.into();
        self
    }
    /// Y axis label (drawn rotated).
    pub fn y_label(&mut self, l: impl Into<String>) -> &mut Self {
        self.y_label = l.into();
        self
    }
    /// Image size in pixels (checked when rendering).
    pub fn size(&mut self, width: u32, height: u32) -> &mut Self {
        self.width = width;
        self.height = height;
        self
    }
    /// One data unit is as long on both axes (maps); ranges are widened to fit.
    pub fn equal_aspect(&mut self, on: bool) -> &mut Self {
        self.equal_aspect = on;
        self
    }
    /// Grid lines at the ticks.
    pub fn grid(&mut self, on: bool) -> &mut Self {
        self.grid = on;
        self
    }
    /// Legend placement.
    pub fn legend(&mut self, pos: LegendPos) -> &mut Self {
        self.legend = pos;
        self
    }
    /// Text size: 1 = 7 px capitals, 2 (default) = 14 px; the title is one step larger on
    /// charts at least 600 px wide.
    pub fn text_scale(&mut self, s: u32) -> &mut Self {
        self.text_scale = s.clamp(1, 8);
        self
    }
    /// Fixes the x range (otherwise: data bounds plus a 4% margin).
    pub fn x_range(&mut self, lo: f64, hi: f64) -> Result<&mut Self, PlotError> {
        check_range("x", lo, hi)?;
        self.x_range = Some((lo, hi));
        Ok(self)
    }
    /// Fixes the y range.
    pub fn y_range(&mut self, lo: f64, hi: f64) -> Result<&mut Self, PlotError> {
        check_range("y", lo, hi)?;
        self.y_range = Some((lo, hi));
        Ok(self)
    }
    /// Only integer x ticks (generations, counts): never 0.5 steps on a short axis.
    pub fn integer_x(&mut self, on: bool) -> &mut Self {
        self.integer_x = on;
        self
    }
    /// Labels a data point. Unlike [`Chart::text`], the label is placed when drawn: next to
    /// its point where it covers no other point label and no scatter marker, else further
    /// out with a thin leader line to its point; a label with no free place is left out.
    pub fn point_label(
        &mut self,
        at: (f64, f64),
        text: impl Into<String>,
        style: Style,
    ) -> &mut Self {
        self.items.push(Item::PointLabel { at, text: text.into(), style });
        self
    }
    /// A polyline through `pts` (broken at non-finite points).
    pub fn line(&mut self, pts: &[(f64, f64)], style: Style) -> &mut Self {
        self.items.push(Item::Line { pts: pts.to_vec(), style });
        self
    }
    /// A line from parallel `xs`, `ys`.
    pub fn line_xy(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        style: Style,
    ) -> Result<&mut Self, PlotError> {
        check_len("line_xy", xs.len(), ys.len())?;
        let pts: Vec<_> = xs.iter().copied().zip(ys.iter().copied()).collect();
        Ok(self.line(&pts, style))
    }
    /// The region between `lo` and `hi` over `xs`, filled with `style.fill` (default: the
    /// colour at alpha 64); broken at non-finite values.
    pub fn band(
        &mut self,
        xs: &[f64],
        lo: &[f64],
        hi: &[f64],
        style: Style,
    ) -> Result<&mut Self, PlotError> {
        check_len("band (lo)", xs.len(), lo.len())?;
        check_len("band (hi)", xs.len(), hi.len())?;
        self.items.push(Item::Band { xs: xs.to_vec(), lo: lo.to_vec(), hi: hi.to_vec(), style });
        Ok(self)
    }
    /// A mean line with a ± `err` band (e.g. standard error) in the same colour; the label
    /// goes on the line.
    pub fn line_band(
        &mut self,
        xs: &[f64],
        mean: &[f64],
        err: &[f64],
        style: Style,
    ) -> Result<&mut Self, PlotError> {
        check_len("line_band (mean)", xs.len(), mean.len())?;
        check_len("line_band (err)", xs.len(), err.len())?;
        let lo: Vec<f64> = mean.iter().zip(err).map(|(m, e)| m - e.abs()).collect();
        let hi: Vec<f64> = mean.iter().zip(err).map(|(m, e)| m + e.abs()).collect();
        let band_style = Style { label: None, ..style.clone() };
        self.band(xs, &lo, &hi, band_style)?;
        self.line_xy(xs, mean, style)
    }
    /// Scatter points with `style.marker` of `style.marker_size` px.
    pub fn scatter(&mut self, pts: &[(f64, f64)], style: Style) -> &mut Self {
        self.items.push(Item::Scatter { pts: pts.to_vec(), style });
        self
    }
    /// A closed polygon: outline in `style.color` (width 0 = none), fill `style.fill`.
    pub fn polygon(&mut self, pts: &[(f64, f64)], style: Style) -> &mut Self {
        self.items.push(Item::Polygon { pts: pts.to_vec(), style });
        self
    }
    /// A circle of `radius` data units (an ellipse unless equal aspect).
    pub fn circle(&mut self, center: (f64, f64), radius: f64, style: Style) -> &mut Self {
        self.items.push(Item::Circle { center, radius, style });
        self
    }
    /// A horizontal line across the plot at `y` (e.g. a baseline).
    pub fn hline(&mut self, y: f64, style: Style) -> &mut Self {
        self.items.push(Item::HLine { y, style });
        self
    }
    /// A vertical line across the plot at `x`.
    pub fn vline(&mut self, x: f64, style: Style) -> &mut Self {
        self.items.push(Item::VLine { x, style });
        self
    }
    /// Text at a data point, vertically centred on it, in `style.color`.
    pub fn text(
        &mut self,
        at: (f64, f64),
        text: impl Into<String>,
        anchor: Anchor,
        style: Style,
    ) -> &mut Self {
        self.items.push(Item::Text { at, text: text.into(), anchor, style });
        self
    }

    /// The plot area and data-to-pixel mapping this chart renders with.
    pub fn plot_area(&self) -> Result<PlotArea, PlotError> {
        check_size(self.width, self.height)?;
        Ok(layout::compute(self, 0.0, 0.0))
    }
    /// Renders to an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        Figure::single(self).to_svg()
    }
    /// Renders to RGB pixels.
    pub fn to_rgb(&self) -> Result<RgbImage, PlotError> {
        Figure::single(self).to_rgb()
    }
    /// Renders to a PNG file's bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        Figure::single(self).to_png()
    }
    /// Writes `STEM.svg` and `STEM.png` (any extension of `stem` is replaced); returns both
    /// paths.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<(PathBuf, PathBuf), PlotError> {
        Figure::single(self).save(stem)
    }
}

/// Several charts on a grid (row-major, `columns` per row) under a common title. Each cell is
/// as large as the largest chart.
#[derive(Clone, Debug)]
pub struct Figure {
    pub(crate) title: String,
    pub(crate) columns: usize,
    pub(crate) charts: Vec<Chart>,
}

impl Figure {
    /// An empty figure (one row: columns = number of charts, until [`Figure::columns`]).
    pub fn new(title: impl Into<String>) -> Self {
        Self { title: title.into(), columns: 0, charts: Vec::new() }
    }
    fn single(chart: &Chart) -> Self {
        Self { title: String::new(), columns: 1, charts: vec![chart.clone()] }
    }
    /// Charts per row (0 = all in one row).
    pub fn columns(&mut self, n: usize) -> &mut Self {
        self.columns = n;
        self
    }
    /// Appends a chart.
    pub fn push(&mut self, chart: Chart) -> &mut Self {
        self.charts.push(chart);
        self
    }
    /// Renders to an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let (w, h) = self.size()?;
        let mut c = svg::SvgCanvas::new(w, h);
        layout::draw_figure(self, &mut c);
        Ok(c.finish())
    }
    /// Renders to RGB pixels.
    pub fn to_rgb(&self) -> Result<RgbImage, PlotError> {
        let (w, h) = self.size()?;
        let mut c = raster::Raster::new(w, h);
        layout::draw_figure(self, &mut c);
        Ok(c.finish())
    }
    /// Renders to a PNG file's bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        Ok(self.to_rgb()?.to_png())
    }
    /// Writes `STEM.svg` and `STEM.png`; returns both paths.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<(PathBuf, PathBuf), PlotError> {
        let stem = stem.as_ref();
        let svg_path = stem.with_extension("svg");
        let png_path = stem.with_extension("png");
        write_file(&svg_path, self.to_svg()?.as_bytes())?;
        write_file(&png_path, &self.to_png()?)?;
        Ok((svg_path, png_path))
    }
    pub(crate) fn grid_shape(&self) -> (usize, usize) {
        let n = self.charts.len().max(1);
        let cols = if self.columns == 0 { n } else { self.columns.min(n) };
        (cols, n.div_ceil(cols))
    }
    pub(crate) fn title_height(&self) -> u32 {
        if self.title.is_empty() {
            0
        } else {
            let s = self.charts.first().map_or(2, |c| c.text_scale) + 1;
            font::CAP * s + 24
        }
    }
    /// Cell size and total size.
    pub(crate) fn cell(&self) -> (u32, u32) {
        let cw = self.charts.iter().map(|c| c.width).max().unwrap_or(0);
        let ch = self.charts.iter().map(|c| c.height).max().unwrap_or(0);
        (cw, ch)
    }
    fn size(&self) -> Result<(u32, u32), PlotError> {
        if self.charts.is_empty() {
            return Err(PlotError::EmptyFigure(self.title.clone()));
        }
        for c in &self.charts {
            check_size(c.width, c.height)?;
        }
        let (cols, rows) = self.grid_shape();
        let (cw, ch) = self.cell();
        let w = u64::from(cw) * cols as u64;
        let h = u64::from(ch) * rows as u64 + u64::from(self.title_height());
        let clamp = |v: u64| u32::try_from(v).unwrap_or(u32::MAX);
        check_size(clamp(w), clamp(h))?;
        Ok((clamp(w), clamp(h)))
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    std::fs::write(path, bytes).map_err(|source| PlotError::Io { path: path.to_path_buf(), source })
}

fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    if (MIN_SIZE..=MAX_SIZE).contains(&width) && (MIN_SIZE..=MAX_SIZE).contains(&height) {
        Ok(())
    } else {
        Err(PlotError::BadSize { width, height })
    }
}

fn check_len(what: &'static str, first: usize, second: usize) -> Result<(), PlotError> {
    if first == second {
        Ok(())
    } else {
        Err(PlotError::LengthMismatch { what, first, second })
    }
}

fn check_range(axis: &'static str, lo: f64, hi: f64) -> Result<(), PlotError> {
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok(())
    } else {
        Err(PlotError::BadRange { axis, lo, hi })
    }
}
