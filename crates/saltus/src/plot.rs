//! Plots: bifurcation diagrams, time series, phase portraits and Poincare sections, as PNG or
//! SVG (by the file's extension), drawn with plotters and a bundled DejaVu Sans font, so no
//! system font is needed.

use crate::error::{Error, Result};
use crate::model::Phase;
use crate::models::jumper_floor::sweep::Sweep;
use crate::simulate::Run;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Pixel size of every figure.
pub const SIZE: (u32, u32) = (1200, 900);

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .unwrap_or_else(|_| panic!("the bundled font is a valid TTF"));
    });
}

pub(crate) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws `draw` to `path`, PNG or SVG by extension.
pub(crate) fn render(
    path: &Path,
    draw: impl Fn(DrawingArea<BitMapBackend, Shift>) -> DrawResult,
    draw_svg: impl Fn(DrawingArea<SVGBackend, Shift>) -> DrawResult,
) -> Result<()> {
    register_font();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let fail = |message: String| Error::Plot {
        path: path.display().to_string(),
        message,
    };
    match ext.as_deref() {
        Some("png") => draw(BitMapBackend::new(path, SIZE).into_drawing_area()),
        Some("svg") => {
            let mut text = String::new();
            RASTERS.with(|r| *r.borrow_mut() = Some(Vec::new()));
            let drawn = draw_svg(SVGBackend::with_string(&mut text, SIZE).into_drawing_area());
            let layers = RASTERS.with(|r| r.borrow_mut().take()).unwrap_or_default();
            drawn.and_then(|()| {
                let text = embed_rasters(text, &layers)?;
                std::fs::write(path, text).map_err(|e| e.into())
            })
        }
        _ => return Err(fail("unknown extension (use .png or .svg)".into())),
    }
    .map_err(|e| fail(e.to_string()))
}

thread_local! {
    /// While an SVG is drawn: the dense layers drawn so far, each an RGBA image of the whole
    /// figure ([`dense`]). `None` while a PNG is drawn.
    static RASTERS: std::cell::RefCell<Option<Vec<Vec<u8>>>> = const { std::cell::RefCell::new(None) };
}

/// The text that stands for dense layer `k` in the SVG until [`embed_rasters`] replaces it.
fn raster_marker(k: usize) -> String {
    format!("saltus-raster-{k}")
}

/// Draws a dense scatter of one-pixel points (a bifurcation diagram's hundreds of thousands of
/// Poincare points). In a PNG they are pixels. In an SVG, where each would be an element
/// (about 10 MB for Fig. 6), they are one embedded PNG of the figure's size with a transparent
/// background, drawn in the same place in the drawing order (above the grid, below what is
/// drawn after), while axes, text and lines stay vector.
fn dense<'a, 'c, DB: DrawingBackend + 'a>(
    chart: &'c mut Chart<'a, DB>,
    points: impl Iterator<Item = (f64, f64)>,
    colour: RGBColor,
) -> std::result::Result<&'c mut plotters::chart::SeriesAnno<'a, DB>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let svg = RASTERS.with(|r| r.borrow().is_some());
    if !svg {
        return Ok(chart.draw_series(points.map(|p| Pixel::new(p, colour)))?);
    }
    let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
    let mut rgba = vec![0u8; w * h * 4];
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    for p in points {
        let (px, py) = chart.backend_coord(&p);
        if xr.contains(&px) && yr.contains(&py) && px >= 0 && py >= 0 {
            let i = 4 * (py as usize * w + px as usize);
            if i + 4 <= rgba.len() {
                rgba[i..i + 4].copy_from_slice(&[colour.0, colour.1, colour.2, 255]);
            }
        }
    }
    let k = RASTERS.with(|r| {
        let mut r = r.borrow_mut();
        let layers = r.as_mut().expect("checked above");
        layers.push(rgba);
        layers.len() - 1
    });
    let at = (chart.x_range().start, chart.y_range().start);
    Ok(chart.draw_series(std::iter::once(Text::new(
        raster_marker(k),
        at,
        ("sans-serif", 10),
    )))?)
}

/// Replaces each dense layer's marker text in the SVG `text` by an `<image>` of the layer, a
/// PNG in a `data:` URL.
fn embed_rasters(
    mut text: String,
    layers: &[Vec<u8>],
) -> std::result::Result<String, Box<dyn std::error::Error>> {
    use image::ImageEncoder;
    for (k, rgba) in layers.iter().enumerate() {
        let mut png = Vec::new();
        image::codecs::png::PngEncoder::new(&mut png).write_image(
            rgba,
            SIZE.0,
            SIZE.1,
            image::ExtendedColorType::Rgba8,
        )?;
        // plotters writes `<text ...>\nmarker\n</text>`.
        let marker = format!(">\n{}\n<", raster_marker(k));
        let at = text
            .find(&marker)
            .ok_or("a dense layer's marker is missing")?;
        let start = text[..at]
            .rfind("<text")
            .ok_or("a dense layer's marker is malformed")?;
        let end = text[at..]
            .find("</text>")
            .map(|e| at + e + "</text>".len())
            .ok_or("a dense layer's marker is malformed")?;
        let image = format!(
            "<image x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" href=\"data:image/png;base64,{}\"/>",
            SIZE.0,
            SIZE.1,
            base64(&png)
        );
        text.replace_range(start..end, &image);
    }
    Ok(text)
}

/// Standard base64 with padding (RFC 4648).
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Tick labels without `-0.0`.
fn tick(v: &f64) -> String {
    let v = if v.abs() < 1e-12 { 0.0 } else { *v };
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart on `area` with the margins and label areas shared by every figure.
fn panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    title: Option<&str>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> std::result::Result<Chart<'a, DB>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let (x, y) = (drawable(x)?, drawable(y)?);
    let mut builder = ChartBuilder::on(area);
    if let Some(title) = title {
        builder.caption(title, ("sans-serif", 28));
    }
    Ok(builder
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)?)
}

/// Largest axis coordinate a figure draws: past it the tick arithmetic of plotters overflows
/// (and once looped for ever on a range reaching 1.7e308).
const MAX_COORDINATE: f64 = 1e150;

/// An axis range that plotters can lay out: finite, within `MAX_COORDINATE`, and at least a
/// relative `1e-9` wide (a narrower one is widened about its centre), else an error.
fn drawable(
    r: std::ops::Range<f64>,
) -> std::result::Result<std::ops::Range<f64>, Box<dyn std::error::Error>> {
    let (a, b) = (r.start, r.end);
    if !(a.is_finite() && b.is_finite()) || a.abs().max(b.abs()) > MAX_COORDINATE || a > b {
        return Err(format!(
            "axis range [{a:e}, {b:e}] cannot be drawn (coordinates must be finite, ordered and \
             within 1e150 in magnitude)"
        )
        .into());
    }
    let min_width = 1e-9 * a.abs().max(b.abs()).max(1.0);
    if b - a >= min_width {
        return Ok(r);
    }
    let mid = 0.5 * (a + b);
    Ok(mid - 0.5 * min_width..mid + 0.5 * min_width)
}

/// Axis descriptions, tick labels without `-0.0`, and the fonts shared by every figure.
fn mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    x: &str,
    y: &str,
    grid: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut m = chart.configure_mesh();
    if !grid {
        m.disable_mesh();
    }
    m.x_desc(x)
        .y_desc(y)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    Ok(())
}

/// The legend box shared by every figure.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// `[lo, hi]` of the values, padded by 5%.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    // Halves first, so that the span of values near the largest double does not overflow.
    let pad = 0.1 * (0.5 * hi - 0.5 * lo).max(1e-9);
    (lo - pad, hi + pad)
}

const UP: RGBColor = RGBColor(31, 119, 180);
const DOWN: RGBColor = RGBColor(214, 39, 40);
const BODY: RGBColor = RGBColor(31, 119, 180);
const FLOOR: RGBColor = RGBColor(90, 90, 90);
const FORCE: RGBColor = RGBColor(214, 39, 40);
const FLIGHT_SHADE: RGBColor = RGBColor(222, 235, 247);
const CONTACT_SHADE: RGBColor = RGBColor(253, 240, 222);
const RESONANCE: RGBColor = RGBColor(117, 56, 160);

/// The bifurcation diagram of a sweep (the layout of the paper's Fig. 6): Poincare `z` against
/// the parameter, and below it the min and max contact force with the admissibility line.
pub fn bifurcation(sweep: &Sweep, title: &str, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_bifurcation(root, sweep, title),
        |root| draw_bifurcation(root, sweep, title),
    )
}

fn draw_bifurcation<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    sweep: &Sweep,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let name = sweep.config.param.name();
    let (x0, x1) = (sweep.config.from, sweep.config.to);
    let all = sweep.up.iter().chain(&sweep.down);
    let (z0, z1) = range(all.clone().flat_map(|p| p.poincare.iter().map(|q| q[0])));
    let (f0, f1) = range(
        all.clone()
            .flat_map(|p| [p.f_min, p.f_max])
            .chain([sweep.config.admissibility.f_min, 0.0]),
    );
    let (upper, lower) = root.split_vertically(560);
    let mut top = panel(&upper, Some(title), x0..x1, z0..z1)?;
    mesh(&mut top, name, "z at tau = nT (Poincare section)", true)?;
    for (points, colour, label) in [
        (&sweep.up, UP, "sweep up"),
        (&sweep.down, DOWN, "sweep down"),
    ] {
        if points.is_empty() {
            continue;
        }
        dense(
            &mut top,
            points
                .iter()
                .flat_map(|p| p.poincare.iter().map(move |q| (p.value, q[0]))),
            colour,
        )?
        .label(label)
        .legend(move |(x, y)| Circle::new((x, y), 5, colour.filled()));
    }
    legend(&mut top, SeriesLabelPosition::UpperLeft)?;
    let mut bottom = panel(&lower, None, x0..x1, f0..f1)?;
    mesh(&mut bottom, name, "contact force f = F / mg", true)?;
    for (points, colour) in [(&sweep.up, UP), (&sweep.down, DOWN)] {
        bottom.draw_series(LineSeries::new(
            points.iter().map(|p| (p.value, p.f_min)),
            colour.stroke_width(2),
        ))?;
        bottom.draw_series(LineSeries::new(
            points.iter().map(|p| (p.value, p.f_max)),
            colour.mix(0.5).stroke_width(2),
        ))?;
    }
    let limit = sweep.config.admissibility.f_min;
    bottom
        .draw_series(LineSeries::new(
            [(x0, limit), (x1, limit)],
            BLACK.stroke_width(2),
        ))?
        .label(format!("admissibility limit f = {limit}"))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    bottom
        .draw_series(std::iter::once(PathElement::new(
            [(x0, f1), (x0, f1)],
            UP.stroke_width(2),
        )))?
        .label("min f (dark) and max f (light)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], UP.stroke_width(2)));
    legend(&mut bottom, SeriesLabelPosition::LowerLeft)?;
    root.present()?;
    Ok(())
}

/// Time series of a run with dense samples: the floor `u0` and the body `u1` against `tau / T`,
/// and below them the contact force `f`, with contact and flight shaded.
pub fn time_series(run: &Run, title: &str, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_time_series(root, run, title),
        |root| draw_time_series(root, run, title),
    )
}

fn flight_spans(run: &Run) -> Vec<(f64, f64)> {
    let mut spans = Vec::new();
    let mut open: Option<f64> = None;
    for s in &run.samples {
        match (s.phase, open) {
            (Phase::Flight, None) => open = Some(s.cycles),
            (Phase::Contact, Some(a)) => {
                spans.push((a, s.cycles));
                open = None;
            }
            _ => {}
        }
    }
    if let (Some(a), Some(last)) = (open, run.samples.last()) {
        spans.push((a, last.cycles));
    }
    spans
}

fn draw_time_series<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    run: &Run,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let s = &run.samples;
    let (x0, x1) = range(s.iter().map(|p| p.cycles));
    let (y0, y1) = range(s.iter().flat_map(|p| [p.u0, p.u1]));
    let (f0, f1) = range(s.iter().map(|p| p.f).chain([0.0]));
    let spans = flight_spans(run);
    let (upper, lower) = root.split_vertically(560);
    let mut top = panel(&upper, Some(title), x0..x1, y0..y1)?;
    mesh(
        &mut top,
        "tau / T (forcing cycles)",
        "displacement / y_s",
        true,
    )?;
    top.draw_series(std::iter::once(Rectangle::new(
        [(x0, y0), (x1, y1)],
        CONTACT_SHADE.filled(),
    )))?
    .label("contact")
    .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], CONTACT_SHADE.filled()));
    top.draw_series(
        spans
            .iter()
            .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], FLIGHT_SHADE.filled())),
    )?
    .label("flight")
    .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], FLIGHT_SHADE.filled()));
    top.draw_series(LineSeries::new(
        s.iter().map(|p| (p.cycles, p.u0)),
        FLOOR.stroke_width(2),
    ))?
    .label("floor u0 = eta cos(Omega tau)")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FLOOR.stroke_width(2)));
    top.draw_series(LineSeries::new(
        s.iter().map(|p| (p.cycles, p.u1)),
        BODY.stroke_width(2),
    ))?
    .label("body u1 = z + u0")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BODY.stroke_width(2)));
    legend(&mut top, SeriesLabelPosition::UpperRight)?;
    let mut bottom = panel(&lower, None, x0..x1, f0..f1)?;
    mesh(
        &mut bottom,
        "tau / T (forcing cycles)",
        "contact force f = F / mg",
        true,
    )?;
    bottom.draw_series(std::iter::once(Rectangle::new(
        [(x0, f0), (x1, f1)],
        CONTACT_SHADE.filled(),
    )))?;
    bottom.draw_series(
        spans
            .iter()
            .map(|&(a, b)| Rectangle::new([(a, f0), (b, f1)], FLIGHT_SHADE.filled())),
    )?;
    bottom.draw_series(LineSeries::new(
        s.iter().map(|p| (p.cycles, p.f)),
        FORCE.stroke_width(2),
    ))?;
    root.present()?;
    Ok(())
}

/// The phase portrait `(z, z')` of a run's dense samples, with its Poincare points marked.
pub fn phase_portrait(run: &Run, title: &str, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_phase_portrait(root, run, title),
        |root| draw_phase_portrait(root, run, title),
    )
}

fn draw_phase_portrait<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    run: &Run,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let s = &run.samples;
    let (x0, x1) = range(
        s.iter()
            .map(|p| p.z)
            .chain(run.poincare.iter().map(|p| p.z)),
    );
    let (y0, y1) = range(
        s.iter()
            .map(|p| p.zdot)
            .chain(run.poincare.iter().map(|p| p.zdot)),
    );
    let mut chart = panel(&root, Some(title), x0..x1, y0..y1)?;
    mesh(&mut chart, "z = u1 - u0", "z'", true)?;
    chart
        .draw_series(LineSeries::new(
            s.iter().map(|p| (p.z, p.zdot)),
            BODY.mix(0.6).stroke_width(1),
        ))?
        .label("trajectory")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BODY.stroke_width(2)));
    chart
        .draw_series(
            run.poincare
                .iter()
                .map(|p| Circle::new((p.z, p.zdot), 5, FORCE.filled())),
        )?
        .label("Poincare points (tau = nT)")
        .legend(|(x, y)| Circle::new((x, y), 5, FORCE.filled()));
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// A Poincare section: many points `(z, z')` at `tau = nT`, for chaotic attractors (the paper's
/// Fig. 7). `sets` are drawn in different colours with their labels.
pub fn poincare_section(sets: &[(&str, &[[f64; 2]])], title: &str, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_section(root, sets, title),
        |root| draw_section(root, sets, title),
    )
}

fn draw_section<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    sets: &[(&str, &[[f64; 2]])],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    const COLOURS: [RGBColor; 4] = [UP, DOWN, RGBColor(44, 160, 44), RGBColor(148, 103, 189)];
    root.fill(&WHITE)?;
    let (x0, x1) = range(sets.iter().flat_map(|(_, p)| p.iter().map(|q| q[0])));
    let (y0, y1) = range(sets.iter().flat_map(|(_, p)| p.iter().map(|q| q[1])));
    let mut chart = panel(&root, Some(title), x0..x1, y0..y1)?;
    mesh(&mut chart, "z at tau = nT", "z' at tau = nT", true)?;
    for (i, (label, points)) in sets.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(
                points
                    .iter()
                    .map(|q| Circle::new((q[0], q[1]), 1, colour.filled())),
            )?
            .label(*label)
            .legend(move |(x, y)| Circle::new((x, y), 5, colour.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// Continued branches of periodic orbits (`z` of the orbit at `tau = 0` against the parameter,
/// every point of a period-`n` orbit), stable solid and unstable dashed, over the Poincare
/// points of a brute-force sweep if given, with the located bifurcations marked.
pub fn branches(
    cont: &crate::models::jumper_floor::continuation::Continuation,
    sweep: Option<&Sweep>,
    name: &str,
    title: &str,
    path: &Path,
) -> Result<()> {
    render(
        path,
        |root| draw_branches(root, cont, sweep, name, title),
        |root| draw_branches(root, cont, sweep, name, title),
    )
}

fn draw_branches<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    cont: &crate::models::jumper_floor::continuation::Continuation,
    sweep: Option<&Sweep>,
    name: &str,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use crate::analysis::section::map_n;
    use crate::models::jumper_floor::JumperFloor;
    root.fill(&WHITE)?;
    // Every point of each orbit: iterate the map through its period.
    let mut curves: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for b in &cont.branches {
        for k in 0..b.period {
            let mut run: Vec<(f64, f64)> = Vec::new();
            let mut stable = None;
            for p in &b.points {
                let Ok(params) = cont_params(cont, p.value) else {
                    continue;
                };
                let z = if k == 0 {
                    p.x[0]
                } else {
                    let Ok(img) =
                        JumperFloor::new(params).and_then(|sys| map_n(&sys, 0.0, &p.x, k, false))
                    else {
                        continue;
                    };
                    img.x[0]
                };
                if stable.is_some_and(|s| s != p.stable) {
                    if let Some(&last) = run.last() {
                        curves.push((stable.unwrap_or(true), std::mem::take(&mut run)));
                        run.push(last);
                    }
                }
                stable = Some(p.stable);
                run.push((p.value, z));
            }
            if !run.is_empty() {
                curves.push((stable.unwrap_or(true), run));
            }
        }
    }
    let xs = curves.iter().flat_map(|(_, c)| c.iter().map(|p| p.0));
    let ys = curves.iter().flat_map(|(_, c)| c.iter().map(|p| p.1));
    let (x0, x1) = match sweep {
        Some(s) => (s.config.from, s.config.to),
        None => range(xs),
    };
    let sweep_z = sweep
        .into_iter()
        .flat_map(|s| s.up.iter().chain(&s.down))
        .flat_map(|p| p.poincare.iter().map(|q| q[0]));
    let (y0, y1) = range(ys.chain(sweep_z));
    let mut chart = panel(&root, Some(title), x0..x1, y0..y1)?;
    mesh(&mut chart, name, "z at tau = nT", true)?;
    if let Some(s) = sweep {
        dense(
            &mut chart,
            s.up.iter()
                .chain(&s.down)
                .flat_map(|p| p.poincare.iter().map(move |q| (p.value, q[0]))),
            RGBColor(170, 170, 170),
        )?
        .label("brute-force sweep")
        .legend(|(x, y)| Circle::new((x, y), 4, RGBColor(170, 170, 170).filled()));
    }
    let mut labelled = [false, false];
    for (stable, c) in &curves {
        let style = if *stable {
            UP.stroke_width(2)
        } else {
            DOWN.stroke_width(2)
        };
        let series = if *stable {
            chart.draw_series(LineSeries::new(c.iter().copied(), style))?
        } else {
            chart.draw_series(DashedLineSeries::new(c.iter().copied(), 8, 6, style))?
        };
        let i = usize::from(!*stable);
        if !labelled[i] {
            labelled[i] = true;
            let colour = if *stable { UP } else { DOWN };
            series
                .label(if *stable {
                    "stable orbits"
                } else {
                    "unstable orbits (dashed)"
                })
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
    }
    chart
        .draw_series(
            cont.bifurcations
                .iter()
                .map(|b| Cross::new((b.value, b.x[0]), 7, BLACK.stroke_width(2))),
        )?
        .label("bifurcations")
        .legend(|(x, y)| Cross::new((x, y), 6, BLACK.stroke_width(2)));
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}

fn cont_params(
    cont: &crate::models::jumper_floor::continuation::Continuation,
    value: f64,
) -> Result<crate::model::Params> {
    cont.config.param.apply(cont.config.base, value)
}

fn regime_colour(r: &crate::analysis::classify::Classified) -> (RGBColor, String) {
    use crate::analysis::classify::Classified;
    match r {
        Classified::Bobbing => (RGBColor(190, 190, 190), "bobbing".into()),
        Classified::Airborne => (RGBColor(188, 189, 34), "airborne (no contact)".into()),
        Classified::Periodic(1) => (RGBColor(31, 119, 180), "P1 jumping".into()),
        Classified::Periodic(2) => (RGBColor(44, 160, 44), "P2 jumping".into()),
        Classified::Periodic(4) => (RGBColor(255, 127, 14), "P4 jumping".into()),
        Classified::Periodic(3) => (RGBColor(23, 190, 207), "P3 jumping".into()),
        Classified::Periodic(_) => (RGBColor(148, 103, 189), "other P-n jumping".into()),
        Classified::Chaotic => (RGBColor(214, 39, 40), "chaotic".into()),
        Classified::LongPeriod => (RGBColor(247, 182, 210), "long-period".into()),
    }
}

/// A regime map: each grid point coloured by its regime, the closed-form grazing curve where one
/// axis is `eta`, and black dots on the admissibility boundary (`f >= f_limit` on one side).
pub fn regime_map(
    cfg: &crate::models::jumper_floor::map::MapConfig,
    rows: &[Vec<crate::models::jumper_floor::map::Cell>],
    title: &str,
    path: &Path,
) -> Result<()> {
    render(
        path,
        |root| draw_regime_map(root, cfg, rows, title),
        |root| draw_regime_map(root, cfg, rows, title),
    )
}

fn draw_regime_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    cfg: &crate::models::jumper_floor::map::MapConfig,
    rows: &[Vec<crate::models::jumper_floor::map::Cell>],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use crate::model::SweepParam;
    root.fill(&WHITE)?;
    let (x0, x1, y0, y1) = (cfg.x.from, cfg.x.to, cfg.y.from, cfg.y.to);
    let (dx, dy) = (
        (x1 - x0) / (cfg.x.n - 1) as f64,
        (y1 - y0) / (cfg.y.n - 1) as f64,
    );
    let mut chart = panel(
        &root,
        Some(title),
        x0 - dx / 2.0..x1 + dx / 2.0,
        y0 - dy / 2.0..y1 + dy / 2.0,
    )?;
    mesh(&mut chart, cfg.x.param.name(), cfg.y.param.name(), false)?;
    let mut seen: Vec<String> = Vec::new();
    for c in rows.iter().flatten() {
        let (colour, _) = regime_colour(&c.regime);
        chart.draw_series(std::iter::once(Rectangle::new(
            [
                (c.x - dx / 2.0, c.y - dy / 2.0),
                (c.x + dx / 2.0, c.y + dy / 2.0),
            ],
            colour.filled(),
        )))?;
    }
    // Legend: one entry per regime present.
    for c in rows.iter().flatten() {
        let (colour, label) = regime_colour(&c.regime);
        if !seen.contains(&label) {
            seen.push(label.clone());
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled())
                });
        }
    }
    // Admissibility boundary.
    let grid: std::collections::HashMap<(usize, usize), &crate::models::jumper_floor::map::Cell> =
        rows.iter().flatten().map(|c| ((c.ix, c.iy), c)).collect();
    let edge = rows.iter().flatten().filter(|c| {
        [(c.ix + 1, c.iy), (c.ix, c.iy + 1)]
            .iter()
            .any(|k| grid.get(k).is_some_and(|o| o.admissible != c.admissible))
    });
    chart
        .draw_series(edge.map(|c| Circle::new((c.x, c.y), 1, BLACK.filled())))?
        .label("admissibility boundary (f = limit)")
        .legend(|(x, y)| Circle::new((x + 8, y), 3, BLACK.filled()));
    // Closed-form grazing curve eta_g, where one axis is eta.
    let curve: Vec<(f64, f64)> = match (cfg.x.param, cfg.y.param) {
        (other, SweepParam::Eta) | (SweepParam::Eta, other) => (0..=400)
            .filter_map(|i| {
                let (ax, is_x) = if cfg.y.param == SweepParam::Eta {
                    (cfg.x, true)
                } else {
                    (cfg.y, false)
                };
                let v = ax.from + (ax.to - ax.from) * i as f64 / 400.0;
                let (omega, gamma) = match other {
                    SweepParam::Omega => (v, cfg.base.gamma),
                    SweepParam::Gamma => (cfg.base.omega, v),
                    SweepParam::Eta => return None,
                };
                let g = crate::bobbing::grazing_eta(omega, gamma).ok()?;
                let (lo, hi) = if is_x { (y0, y1) } else { (x0, x1) };
                (g >= lo && g <= hi).then_some(if is_x { (v, g) } else { (g, v) })
            })
            .collect(),
        _ => Vec::new(),
    };
    if !curve.is_empty() {
        chart.draw_series(LineSeries::new(
            curve.iter().copied(),
            WHITE.stroke_width(5),
        ))?;
        chart
            .draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))?
            .label("grazing eta_g (closed form)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}

/// A basin plot: each initial condition `(z, z')` coloured by the attractor it goes to.
pub fn basin_map(
    b: &crate::models::jumper_floor::map::Basins,
    title: &str,
    path: &Path,
) -> Result<()> {
    render(
        path,
        |root| draw_basins(root, b, title),
        |root| draw_basins(root, b, title),
    )
}

fn draw_basins<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    b: &crate::models::jumper_floor::map::Basins,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    const PALETTE: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    root.fill(&WHITE)?;
    let c = &b.config;
    let (nz, nv) = (c.z.2, c.zdot.2);
    let (dz, dv) = (
        (c.z.1 - c.z.0) / (nz - 1) as f64,
        (c.zdot.1 - c.zdot.0) / (nv - 1) as f64,
    );
    let mut chart = panel(
        &root,
        Some(title),
        c.z.0 - dz / 2.0..c.z.1 + dz / 2.0,
        c.zdot.0 - dv / 2.0..c.zdot.1 + dv / 2.0,
    )?;
    mesh(&mut chart, "z at tau = 0", "z' at tau = 0", false)?;
    for (k, id) in b.ids.iter().enumerate() {
        let (iz, iv) = (k % nz, k / nz);
        let (z, v) = (c.z.0 + dz * iz as f64, c.zdot.0 + dv * iv as f64);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(z - dz / 2.0, v - dv / 2.0), (z + dz / 2.0, v + dv / 2.0)],
            PALETTE[id % PALETTE.len()].filled(),
        )))?;
    }
    for a in &b.attractors {
        let colour = PALETTE[a.id % PALETTE.len()];
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label(format!(
                "attractor {}: {} ({} points)",
                a.id + 1,
                a.regime.label(),
                a.count
            ))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present()?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The assessment (`saltus assess`).
// ---------------------------------------------------------------------------------------------

/// The colour and legend of a regime label of [`crate::assess::RegimeReport`].
fn label_colour(label: &str) -> (RGBColor, String) {
    use crate::analysis::classify::Classified;
    let c = match label {
        "bobbing" => Classified::Bobbing,
        "airborne" => Classified::Airborne,
        "chaotic" => Classified::Chaotic,
        l => match l.strip_prefix('P').and_then(|n| n.parse::<usize>().ok()) {
            Some(n) => Classified::Periodic(n),
            None => Classified::LongPeriod,
        },
    };
    let (colour, name) = regime_colour(&c);
    let name = if name == "long-period" {
        "aperiodic".to_string()
    } else {
        name
    };
    (colour, name)
}

/// At most `2 bins` points of `(x, y)` that keep each bin's lowest and highest `y` in order: a
/// dense trace drawn as its envelope, looking the same at the figure's resolution.
fn envelope(x: &[f64], y: &[f64], bins: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * bins {
        return x.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let mut out = Vec::with_capacity(2 * bins + 2);
    for b in 0..bins {
        let (i0, i1) = (b * n / bins, ((b + 1) * n / bins).max(b * n / bins + 1));
        let (mut lo, mut hi) = (i0, i0);
        for i in i0..i1 {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, c) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

/// The time histories of an assessment: structure displacement (mm), acceleration (m/s^2) with
/// its 1-s running RMS (Wb) and the RMS limit, and the crowd's force on the structure (kN).
pub fn assessment(a: &crate::assess::Assessment, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_assessment(root, a),
        |root| draw_assessment(root, a),
    )
}

fn draw_assessment<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    a: &crate::assess::Assessment,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use crate::assess::Quantity;
    use crate::vibration::Weighting;
    root.fill(&WHITE)?;
    let h = &a.histories;
    let title = format!(
        "{} — structure response, jumping at {:.3} Hz",
        a.title.as_deref().unwrap_or(&a.file),
        a.rate_hz
    );
    let root = root.titled(&title, ("sans-serif", 26))?;
    let panels = root.split_evenly((3, 1));
    let t1 = h.t_s.last().copied().unwrap_or(1.0);
    let bins = 1500;
    // Displacement.
    let (lo, hi) = range(h.displacement_mm.iter().copied());
    let mut c = panel(&panels[0], None, 0.0..t1, lo..hi)?;
    mesh(&mut c, "time (s)", "displacement (mm)", true)?;
    c.draw_series(LineSeries::new(
        envelope(&h.t_s, &h.displacement_mm, bins),
        FLOOR.stroke_width(1),
    ))?
    .label("structure displacement from the standing-crowd position")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FLOOR.stroke_width(2)));
    legend(&mut c, SeriesLabelPosition::UpperRight)?;
    // Acceleration with the running RMS and the limit.
    let limit = a
        .checks
        .iter()
        .find(|c| c.limit.quantity == Quantity::MaxRunningRms(Some(Weighting::Wb)))
        .map(|c| c.limit.value);
    let (mut lo, mut hi) = range(h.acceleration.iter().copied());
    if let Some(l) = limit {
        lo = lo.min(-1.1 * l);
        hi = hi.max(1.1 * l);
    }
    let mut c = panel(&panels[1], None, 0.0..t1, lo..hi)?;
    mesh(&mut c, "time (s)", "acceleration (m/s²)", true)?;
    c.draw_series(LineSeries::new(
        envelope(&h.t_s, &h.acceleration, bins),
        BODY.mix(0.6).stroke_width(1),
    ))?
    .label("structure acceleration")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BODY.stroke_width(2)));
    c.draw_series(LineSeries::new(
        envelope(&h.t_s, &h.rms_wb, bins),
        BLACK.stroke_width(2),
    ))?
    .label(format!(
        "{:.0}-s running RMS, Wb-weighted (max {:.3} m/s²)",
        a.options.rms_window_s, a.vibration.max_rms_wb
    ))
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    if let Some(l) = limit {
        c.draw_series(LineSeries::new([(0.0, l), (t1, l)], FORCE.stroke_width(2)))?
            .label(format!("RMS limit {l} m/s²"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FORCE.stroke_width(2)));
    }
    legend(&mut c, SeriesLabelPosition::LowerRight)?;
    // Crowd force.
    let (lo, hi) = range(h.crowd_force_kn.iter().copied());
    let mut c = panel(&panels[2], None, 0.0..t1, lo.min(0.0)..hi)?;
    mesh(
        &mut c,
        "time (s)",
        "crowd force on the structure (kN)",
        true,
    )?;
    c.draw_series(LineSeries::new(
        envelope(&h.t_s, &h.crowd_force_kn, bins),
        FORCE.stroke_width(1),
    ))?
    .label("total contact force of the crowd")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FORCE.stroke_width(2)));
    legend(&mut c, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// Dashed vertical lines where a harmonic of the beat meets the occupied structure's mode.
fn resonance_lines<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    s: &crate::assess::Sweep,
    x0: f64,
    x1: f64,
    hi: f64,
    with_legend: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut first = true;
    for &(_, hz) in s.resonances.iter().filter(|r| r.1 >= x0 && r.1 <= x1) {
        let series = c.draw_series(DashedLineSeries::new(
            [(hz, 0.0), (hz, hi)],
            6,
            4,
            RESONANCE.stroke_width(2),
        ))?;
        if with_legend && first {
            first = false;
            series
                .label("n x rate = occupied structure mode (n = 1..4)")
                .legend(|(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], RESONANCE.stroke_width(2))
                });
        }
    }
    Ok(())
}

/// An assessment sweep: the largest 1-s running RMS acceleration (Wb and unweighted) with the
/// limit, and group 1's DLFs and drop-out ratio, against the parameter, with the regime shaded.
pub fn assessment_sweep(s: &crate::assess::Sweep, x_label: &str, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_assessment_sweep(root, s, x_label),
        |root| draw_assessment_sweep(root, s, x_label),
    )
}

fn draw_assessment_sweep<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    s: &crate::assess::Sweep,
    x_label: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use crate::assess::Quantity;
    use crate::vibration::Weighting;
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!("assessment sweep over {}", s.parameter),
        ("sans-serif", 26),
    )?;
    let panels = root.split_evenly((2, 1));
    let xs: Vec<f64> = s.rows.iter().map(|r| r.value).collect();
    let (x0, x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 0.5, x0 + 0.5)
    };
    // Regime bands: each value owns the half-way points to its neighbours.
    let bands: Vec<(f64, f64, RGBColor, String)> = (0..xs.len())
        .map(|i| {
            let a = if i == 0 {
                x0
            } else {
                0.5 * (xs[i - 1] + xs[i])
            };
            let b = if i + 1 == xs.len() {
                x1
            } else {
                0.5 * (xs[i] + xs[i + 1])
            };
            let (c, l) = label_colour(&s.rows[i].regime.label);
            (a, b, c, l)
        })
        .collect();
    let shade = |c: &mut Chart<'_, DB>, lo: f64, hi: f64, with_legend: bool| -> DrawResult {
        let mut seen: Vec<String> = Vec::new();
        for (a, b, colour, label) in &bands {
            let series = c.draw_series(std::iter::once(Rectangle::new(
                [(*a, lo), (*b, hi)],
                colour.mix(0.18).filled(),
            )))?;
            if with_legend && !seen.contains(label) {
                seen.push(label.clone());
                let colour = *colour;
                series
                    .label(format!("regime: {label}"))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.mix(0.4).filled())
                    });
            }
        }
        Ok(())
    };
    // RMS panel.
    let limit = s
        .limits
        .iter()
        .find(|l| l.quantity == Quantity::MaxRunningRms(Some(Weighting::Wb)))
        .map(|l| l.value);
    let wb: Vec<f64> = s.rows.iter().map(|r| r.vibration.max_rms_wb).collect();
    let un: Vec<f64> = s.rows.iter().map(|r| r.vibration.max_rms).collect();
    let (_, mut hi) = range(wb.iter().chain(&un).copied());
    if let Some(l) = limit {
        hi = hi.max(1.2 * l);
    }
    let mut c = panel(&panels[0], None, x0..x1, 0.0..hi)?;
    mesh(
        &mut c,
        x_label,
        "largest 1-s running RMS acceleration (m/s²)",
        true,
    )?;
    shade(&mut c, 0.0, hi, true)?;
    c.draw_series(LineSeries::new(
        xs.iter().copied().zip(un.iter().copied()),
        FLOOR.stroke_width(2),
    ))?
    .label("unweighted")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FLOOR.stroke_width(2)));
    c.draw_series(LineSeries::new(
        xs.iter().copied().zip(wb.iter().copied()),
        BODY.stroke_width(3),
    ))?
    .label("Wb-weighted")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BODY.stroke_width(3)));
    if let Some(l) = limit {
        c.draw_series(LineSeries::new([(x0, l), (x1, l)], FORCE.stroke_width(2)))?
            .label(format!("limit {l} m/s² (Wb)"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FORCE.stroke_width(2)));
    }
    resonance_lines(&mut c, s, x0, x1, hi, true)?;
    legend(&mut c, SeriesLabelPosition::UpperRight)?;
    // DLF panel (group 1).
    let nh = s.rows.first().map_or(0, |r| r.dlfs[0].len());
    let dl = |j: usize| -> Vec<(f64, f64)> {
        s.rows
            .iter()
            .map(|r| (r.value, r.dlfs[0].get(j).copied().unwrap_or(f64::NAN)))
            .filter(|p| p.1.is_finite())
            .collect()
    };
    let (_, hi) = range(
        s.rows
            .iter()
            .flat_map(|r| r.dlfs[0].iter().chain(r.drop_out[0].first()).copied()),
    );
    let hi = hi.max(1.1);
    let mut c = panel(&panels[1], None, x0..x1, 0.0..hi)?;
    mesh(
        &mut c,
        x_label,
        "group 1: DLF (body weights), drop-out ratio",
        true,
    )?;
    shade(&mut c, 0.0, hi, false)?;
    let colours = [BODY, RGBColor(44, 160, 44), RGBColor(255, 127, 14)];
    for (j, &col) in colours.iter().enumerate().take(nh.min(3)) {
        c.draw_series(LineSeries::new(dl(j), col.stroke_width(2)))?
            .label(format!("DLF r{}", j + 1))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    let ratio: Vec<(f64, f64)> = s
        .rows
        .iter()
        .map(|r| (r.value, r.drop_out[0].first().copied().unwrap_or(f64::NAN)))
        .filter(|p| p.1.is_finite())
        .collect();
    c.draw_series(DashedLineSeries::new(ratio, 8, 5, BLACK.stroke_width(2)))?
        .label("drop-out r1 / r1 on a rigid floor")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    resonance_lines(&mut c, s, x0, x1, hi, false)?;
    legend(&mut c, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}
