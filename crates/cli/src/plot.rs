//! Plots of a run (`hexaglide run --plot FILE.svg|FILE.png`): one image with the programmed
//! against the executed tool-tip path (XY and XZ views, equal scales), the contour error along
//! the path over time (µm), and the slider positions and velocities over time.
//!
//! Owns the figure layout, the decimation of long series (each series is cut to a few
//! thousand points, keeping every bucket's extremes so that peaks survive) and the font set-up:
//! plotters is built with `ab_glyph`, which draws only fonts registered at run time, so the
//! first readable font among common system paths (or the file `$HEXAGLIDE_FONT`) is registered; when
//! there is none the figure is drawn without any text (no captions, labels or legends) rather
//! than failing. The format follows the file extension: `.svg` or `.png`.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use controller::evaluate::Sample;
use controller::job::Record;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Size of the figure (pixels; SVG user units).
pub const SIZE: (u32, u32) = (1600, 1200);

/// Most points drawn per series.
pub const MAX_POINTS: usize = 4000;

/// Fonts tried, in order, after `$HEXAGLIDE_FONT`.
const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/usr/share/fonts/noto/NotoSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The font family the figure's text uses (registered by [`font_available`]).
const FAMILY: &str = "sans-serif";

const PROGRAMMED: RGBColor = RGBColor(31, 119, 180);
const EXECUTED: RGBColor = RGBColor(214, 39, 40);
const JOINT_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file name does not end in `.svg` or `.png`.
    #[error("{}: unsupported plot format (the file name must end in .svg or .png)", .0.display())]
    Format(PathBuf),
    /// Drawing or writing the file failed.
    #[error("writing the plot {}: {msg}", path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// What the backend reported.
        msg: String,
    },
}

/// Registers a font once per process: the file named by `$HEXAGLIDE_FONT` if that is set
/// (an unreadable one, e.g. an empty value, means no text), else the first usable one of
/// [`FONT_PATHS`]. Whether text can be drawn.
pub fn font_available() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        let candidates: Vec<PathBuf> = match std::env::var_os("HEXAGLIDE_FONT") {
            Some(f) => vec![PathBuf::from(f)],
            None => FONT_PATHS.iter().map(PathBuf::from).collect(),
        };
        candidates.into_iter().any(|p| {
            let Ok(bytes) = std::fs::read(&p) else {
                return false;
            };
            // register_font keeps the font for the life of the process.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).is_ok()
        })
    })
}

/// Writes the figure of a run to `path` (`.svg` or `.png`): `record` from the trajectory,
/// `executed` the executed tool-tip samples and `contour` their contour errors (mm).
pub fn write_plots(
    path: &Path,
    record: &Record,
    executed: &[Sample],
    contour: &[f64],
) -> Result<(), PlotError> {
    let data = Data::new(record, executed, contour);
    write_with(path, &data, font_available())
}

/// Checks that `path` names a supported format (before a run, so that a long run is not lost
/// to a typo).
pub fn check_path(path: &Path) -> Result<(), PlotError> {
    format_of(path)
        .map(|_| ())
        .ok_or_else(|| PlotError::Format(path.to_path_buf()))
}

/// The image format chosen by the extension of `path`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Option<Format> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "svg" => Some(Format::Svg),
        "png" => Some(Format::Png),
        _ => None,
    }
}

fn write_with(path: &Path, data: &Data, text: bool) -> Result<(), PlotError> {
    let format = format_of(path).ok_or_else(|| PlotError::Format(path.to_path_buf()))?;
    let err = |msg: String| PlotError::Draw {
        path: path.to_path_buf(),
        msg,
    };
    match format {
        Format::Svg => {
            let root = SVGBackend::new(path, SIZE).into_drawing_area();
            draw(&root, data, text).map_err(|e| err(e.to_string()))?;
            root.present().map_err(|e| err(e.to_string()))
        }
        Format::Png => {
            let root = BitMapBackend::new(path, SIZE).into_drawing_area();
            draw(&root, data, text).map_err(|e| err(e.to_string()))?;
            root.present().map_err(|e| err(e.to_string()))
        }
    }
}

/// The decimated series of a figure.
#[derive(Debug, Clone, Default)]
struct Data {
    /// Programmed and executed paths (x, y, z mm).
    programmed: Vec<[f64; 3]>,
    executed: Vec<[f64; 3]>,
    /// Contour error (t s, µm).
    contour: Vec<(f64, f64)>,
    /// Per slider: positions relative to the first knot (t s, mm), that first position (mm),
    /// and velocities (t s, mm/s). The sliders sit hundreds of millimetres apart, so absolute
    /// positions on one axis would hide their motion.
    q: [Vec<(f64, f64)>; 6],
    q0: [f64; 6],
    qd: [Vec<(f64, f64)>; 6],
}

impl Data {
    fn new(record: &Record, executed: &[Sample], contour: &[f64]) -> Data {
        let finite3 = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
        let path = |s: &[Sample]| -> Vec<[f64; 3]> {
            let pts: Vec<[f64; 3]> = s.iter().map(|s| s.p).filter(finite3).collect();
            stride(&pts, MAX_POINTS)
        };
        let finite2 = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let ce: Vec<(f64, f64)> = executed
            .iter()
            .zip(contour)
            .map(|(s, e)| (s.t, e * 1000.0))
            .filter(finite2)
            .collect();
        let joint =
            |f: &dyn Fn(&(f64, kinematics::Joints, kinematics::Joints)) -> f64| -> Vec<(f64, f64)> {
                let v: Vec<(f64, f64)> = record
                    .joints
                    .iter()
                    .map(|k| (k.0, f(k)))
                    .filter(finite2)
                    .collect();
                min_max(&v, MAX_POINTS)
            };
        let q0: [f64; 6] = std::array::from_fn(|i| record.joints.first().map_or(0.0, |k| k.1[i]));
        Data {
            programmed: path(&record.reference),
            executed: path(executed),
            contour: min_max(&ce, MAX_POINTS),
            q: std::array::from_fn(|i| joint(&|k| k.1[i] - q0[i])),
            q0,
            qd: std::array::from_fn(|i| joint(&|k| k.2[i])),
        }
    }
}

/// Every n-th point of `v` so that at most `max` remain (the last point always kept).
fn stride<T: Copy>(v: &[T], max: usize) -> Vec<T> {
    if v.len() <= max || max < 2 {
        return v.to_vec();
    }
    let last = v.len() - 1;
    let step = last.div_ceil(max - 1);
    let mut out: Vec<T> = (0..last).step_by(step).map(|i| v[i]).collect();
    out.push(v[last]);
    out
}

/// A time series cut to at most `max` points: the first and last points, and the smallest and
/// largest value of each of `max / 2 - 1` buckets, in time order.
fn min_max(v: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if v.len() <= max || max < 4 {
        return v.to_vec();
    }
    let inner = &v[1..v.len() - 1];
    let buckets = max / 2 - 1;
    let mut out = Vec::with_capacity(max);
    out.push(v[0]);
    for b in 0..buckets {
        let chunk = &inner[b * inner.len() / buckets..(b + 1) * inner.len() / buckets];
        let Some(first) = chunk.first() else { continue };
        let (mut lo, mut hi) = (first, first);
        let (mut ilo, mut ihi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < lo.1 {
                (lo, ilo) = (p, i);
            }
            if p.1 > hi.1 {
                (hi, ihi) = (p, i);
            }
        }
        match ilo.cmp(&ihi) {
            std::cmp::Ordering::Less => out.extend([*lo, *hi]),
            std::cmp::Ordering::Greater => out.extend([*hi, *lo]),
            std::cmp::Ordering::Equal => out.push(*lo),
        }
    }
    out.push(v[v.len() - 1]);
    out
}

/// The range covering `values`, padded by 5 % (a unit range around a single value; 0..1 when
/// there is none).
fn range_of(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return 0.0..1.0;
    }
    let span = hi - lo;
    if span <= 1e-9 * lo.abs().max(1.0) {
        return lo - 0.5..hi + 0.5;
    }
    lo - 0.05 * span..hi + 0.05 * span
}

/// Widens one of two ranges so that a unit spans the same pixels on both axes of a plotting
/// area of `w` × `h` pixels.
fn equal_aspect(x: Range<f64>, y: Range<f64>, w: f64, h: f64) -> (Range<f64>, Range<f64>) {
    let (xs, ys) = (x.end - x.start, y.end - y.start);
    if w <= 0.0 || h <= 0.0 {
        return (x, y);
    }
    if xs / w > ys / h {
        let grow = (xs * h / w - ys) / 2.0;
        (x, y.start - grow..y.end + grow)
    } else {
        let grow = (ys * w / h - xs) / 2.0;
        (x.start - grow..x.end + grow, y)
    }
}

/// The coordinates of every chart.
type Xy = Cartesian2d<RangedCoordf64, RangedCoordf64>;

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Margins and label areas of a panel (pixels): with text, room for the caption and labels.
struct Frame {
    margin: u32,
    caption: u32,
    x_labels: u32,
    y_labels: u32,
}

impl Frame {
    fn new(text: bool) -> Frame {
        if text {
            Frame {
                margin: 12,
                caption: 30,
                x_labels: 40,
                y_labels: 70,
            }
        } else {
            Frame {
                margin: 12,
                caption: 0,
                x_labels: 0,
                y_labels: 0,
            }
        }
    }

    /// The plotting area's size inside a panel of `dim` pixels.
    fn inner(&self, dim: (u32, u32)) -> (f64, f64) {
        let w = dim.0 as f64 - 2.0 * self.margin as f64 - self.y_labels as f64;
        let h =
            dim.1 as f64 - 2.0 * self.margin as f64 - self.caption as f64 - self.x_labels as f64;
        (w, h)
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    data: &Data,
    text: bool,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 2));
    path_panel(
        &panels[0],
        data,
        (0, 1),
        "Tool-tip path, XY view",
        ("X (mm)", "Y (mm)"),
        text,
    )?;
    path_panel(
        &panels[1],
        data,
        (0, 2),
        "Tool-tip path, XZ view",
        ("X (mm)", "Z (mm)"),
        text,
    )?;
    contour_panel(&panels[2], data, text)?;
    let joints = panels[3].split_evenly((2, 1));
    let start: [String; 6] = std::array::from_fn(|i| format!("q{} from {:.1}", i + 1, data.q0[i]));
    let speed: [String; 6] = std::array::from_fn(|i| format!("v{}", i + 1));
    let caption = "Slider positions (from their start)";
    joint_panel(
        &joints[0],
        &data.q,
        caption,
        "position change (mm)",
        &start,
        text,
    )?;
    joint_panel(
        &joints[1],
        &data.qd,
        "Slider velocities",
        "velocity (mm/s)",
        &speed,
        text,
    )?;
    Ok(())
}

/// A chart on `area` with the frame's margins, and its caption when there is text.
fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
    text: bool,
) -> Result<ChartContext<'a, DB, Xy>, DrawingAreaErrorKind<DB::ErrorType>> {
    let f = Frame::new(text);
    let mut b = ChartBuilder::on(area);
    b.margin(f.margin);
    if text {
        b.caption(caption, (FAMILY, 20))
            .x_label_area_size(f.x_labels)
            .y_label_area_size(f.y_labels);
    }
    b.build_cartesian_2d(x, y)
}

/// Draws the mesh; axis labels and descriptions only with text (without label areas plotters
/// draws no text at all).
fn mesh<DB: DrawingBackend>(
    c: &mut ChartContext<'_, DB, Xy>,
    desc: (&str, &str),
    text: bool,
) -> DrawResult<DB> {
    let mut m = c.configure_mesh();
    m.light_line_style(RGBColor(235, 235, 235));
    if text {
        m.x_desc(desc.0)
            .y_desc(desc.1)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 15));
    }
    m.draw()
}

fn legend<'a, DB: DrawingBackend + 'a>(
    c: &mut ChartContext<'a, DB, Xy>,
    text: bool,
) -> DrawResult<DB> {
    if !text {
        return Ok(());
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FAMILY, 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
}

fn path_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &Data,
    (a, b): (usize, usize),
    caption: &str,
    desc: (&str, &str),
    text: bool,
) -> DrawResult<DB> {
    let all = || data.programmed.iter().chain(&data.executed);
    let x = range_of(all().map(|p| p[a]));
    let y = range_of(all().map(|p| p[b]));
    let (w, h) = Frame::new(text).inner(area.dim_in_pixel());
    let (x, y) = equal_aspect(x, y, w, h);
    let mut c = chart(area, caption, x, y, text)?;
    mesh(&mut c, desc, text)?;
    let series = [
        ("programmed", &data.programmed, PROGRAMMED, 2),
        ("executed", &data.executed, EXECUTED, 1),
    ];
    for (label, pts, colour, width) in series {
        let s = c.draw_series(LineSeries::new(
            pts.iter().map(|p| (p[a], p[b])),
            colour.stroke_width(width),
        ))?;
        if text {
            s.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    legend(&mut c, text)
}

fn contour_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &Data,
    text: bool,
) -> DrawResult<DB> {
    let x = range_of(data.contour.iter().map(|p| p.0));
    let hi = data.contour.iter().map(|p| p.1).fold(0.0, f64::max);
    let y = 0.0..if hi > 0.0 { hi * 1.08 } else { 1.0 };
    let mut c = chart(area, "Contour error of the executed path", x, y, text)?;
    mesh(&mut c, ("time (s)", "contour error (µm)"), text)?;
    c.draw_series(LineSeries::new(
        data.contour.iter().copied(),
        EXECUTED.stroke_width(1),
    ))?;
    Ok(())
}

fn joint_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[Vec<(f64, f64)>; 6],
    caption: &str,
    y_desc: &str,
    names: &[String; 6],
    text: bool,
) -> DrawResult<DB> {
    let x = range_of(series.iter().flatten().map(|p| p.0));
    let y = range_of(series.iter().flatten().map(|p| p.1));
    let mut c = chart(area, caption, x, y, text)?;
    mesh(&mut c, ("time (s)", y_desc), text)?;
    for (i, s) in series.iter().enumerate() {
        let colour = JOINT_COLOURS[i];
        let drawn = c.draw_series(LineSeries::new(s.iter().copied(), colour.stroke_width(1)))?;
        if text {
            drawn.label(&names[i]).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    legend(&mut c, text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::Joints;

    fn tmp(name: &str) -> crate::scratch::Scratch {
        crate::scratch::Scratch::new(name)
    }

    /// A quarter second of a circle of radius 10 mm with a small executed deviation.
    fn circle(n: usize) -> (Record, Vec<Sample>, Vec<f64>) {
        let mut r = Record::default();
        let mut executed = Vec::new();
        let mut contour = Vec::new();
        for i in 0..n {
            let t = i as f64 * 1e-3;
            let a = t * 4.0;
            r.reference.push(Sample {
                t,
                p: [10.0 * a.cos(), 10.0 * a.sin(), 0.1 * t],
            });
            let q = Joints::from_fn(|k, _| 400.0 + k as f64 + a.sin());
            let qd = Joints::from_fn(|k, _| (k as f64 + 1.0) * a.cos());
            r.joints.push((t, q, qd));
            let e = 0.002 * (7.0 * a).sin().abs();
            executed.push(Sample {
                t,
                p: [(10.0 + e) * a.cos(), (10.0 + e) * a.sin(), 0.1 * t],
            });
            contour.push(e);
        }
        (r, executed, contour)
    }

    #[test]
    fn stride_keeps_the_ends_and_bounds_the_count() {
        let v: Vec<usize> = (0..10_001).collect();
        let s = stride(&v, 1000);
        assert!(s.len() <= 1000, "{}", s.len());
        assert!(s.len() >= 900, "{}", s.len());
        assert_eq!(s[0], 0);
        assert_eq!(*s.last().unwrap(), 10_000);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
        let short: Vec<usize> = (0..10).collect();
        assert_eq!(stride(&short, 1000), short);
    }

    #[test]
    fn min_max_keeps_peaks_order_and_bound() {
        let mut v: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64 * 1e-3, (i as f64 * 1e-3).sin()))
            .collect();
        v[31_337].1 = 50.0;
        v[77_777].1 = -40.0;
        let d = min_max(&v, 2000);
        assert!(d.len() <= 2000, "{}", d.len());
        assert!(d.len() >= 1500, "{}", d.len());
        assert_eq!(d[0], v[0]);
        assert_eq!(*d.last().unwrap(), v[v.len() - 1]);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "not in time order");
        assert!(d.contains(&v[31_337]), "lost the positive peak");
        assert!(d.contains(&v[77_777]), "lost the negative peak");
        let short = &v[..100];
        assert_eq!(min_max(short, 2000), short.to_vec());
    }

    #[test]
    fn data_decimates_every_series() {
        let (r, e, c) = circle(20_000);
        let d = Data::new(&r, &e, &c);
        assert!(d.programmed.len() <= MAX_POINTS && d.programmed.len() > MAX_POINTS / 2);
        assert!(d.executed.len() <= MAX_POINTS && d.contour.len() <= MAX_POINTS);
        assert!(
            d.q.iter()
                .chain(&d.qd)
                .all(|s| s.len() <= MAX_POINTS && s.len() > MAX_POINTS / 2)
        );
        // Positions are drawn relative to the start.
        assert_eq!(d.q0[5], 405.0);
        assert!(d.q.iter().all(|s| s[0].1 == 0.0));
        // µm, and the peak survives decimation.
        let peak = d.contour.iter().map(|p| p.1).fold(0.0, f64::max);
        let true_peak = c.iter().copied().fold(0.0, f64::max) * 1000.0;
        assert!((peak - true_peak).abs() < 1e-9, "{peak} vs {true_peak}");
    }

    #[test]
    fn equal_aspect_matches_scales() {
        let (x, y) = equal_aspect(0.0..100.0, 0.0..10.0, 400.0, 200.0);
        assert_eq!(x, 0.0..100.0);
        assert!(((x.end - x.start) / 400.0 - (y.end - y.start) / 200.0).abs() < 1e-12);
        assert!((y.start + y.end - 10.0).abs() < 1e-12, "not centred");
        let (x, y) = equal_aspect(0.0..1.0, 0.0..10.0, 400.0, 200.0);
        assert_eq!(y, 0.0..10.0);
        assert!(((x.end - x.start) / 400.0 - (y.end - y.start) / 200.0).abs() < 1e-12);
    }

    #[test]
    fn ranges_of_degenerate_series_are_usable() {
        assert_eq!(range_of(std::iter::empty()), 0.0..1.0);
        let r = range_of([5.0, 5.0].into_iter());
        assert!(r.start < 5.0 && r.end > 5.0);
        let r = range_of([0.0, 10.0].into_iter());
        assert!(r.start < 0.0 && r.end > 10.0);
    }

    #[test]
    fn without_a_font_the_svg_has_no_text_but_all_series() {
        let (r, e, c) = circle(500);
        let path = tmp("nofont.svg");
        write_with(&path, &Data::new(&r, &e, &c), false).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(!svg.contains("<text"), "text drawn without a font");
        // Two paths in each of two views, one contour error, twelve joint series.
        let lines = svg.matches("<polyline").count() + svg.matches("<path").count();
        assert!(lines >= 2 * 2 + 1 + 12, "{lines} lines");
    }

    #[test]
    fn without_a_font_the_png_draws() {
        let (r, e, c) = circle(500);
        let path = tmp("nofont.png");
        write_with(&path, &Data::new(&r, &e, &c), false).unwrap();
        let png = std::fs::read(&path).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert!(png.len() > 5_000, "{} bytes", png.len());
    }

    #[test]
    fn with_a_font_the_svg_has_captions_and_legends() {
        if !font_available() {
            eprintln!("no system font: the text path cannot be checked here");
            return;
        }
        let (r, e, c) = circle(500);
        let path = tmp("font.svg");
        write_plots(&path, &r, &e, &c).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        for caption in [
            "XY view",
            "XZ view",
            "Contour error",
            "Slider positions",
            "programmed",
            "executed",
            "q6 from 405.0",
            "v6",
        ] {
            assert!(svg.contains(caption), "missing {caption}");
        }
    }

    #[test]
    fn an_empty_run_still_plots() {
        let path = tmp("empty.svg");
        write_plots(&path, &Record::default(), &[], &[]).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 100);
    }

    #[test]
    fn bad_extensions_and_paths_are_errors() {
        let (r, e, c) = circle(10);
        let err = write_plots(Path::new("figure.pdf"), &r, &e, &c).unwrap_err();
        assert!(matches!(err, PlotError::Format(_)), "{err}");
        assert!(matches!(
            write_plots(Path::new("figure"), &r, &e, &c),
            Err(PlotError::Format(_))
        ));
        let missing = tmp("no/such/dir/figure.png");
        let err = write_plots(&missing, &r, &e, &c).unwrap_err();
        assert!(matches!(err, PlotError::Draw { .. }), "{err}");
        let missing = tmp("no/such/dir/figure.svg");
        assert!(matches!(
            write_plots(&missing, &r, &e, &c),
            Err(PlotError::Draw { .. })
        ));
    }
}
