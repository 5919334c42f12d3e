//! Plots: bifurcation diagrams, time series, phase portraits and Poincare sections, as PNG or
//! SVG (by the file's extension), drawn with plotters and a bundled DejaVu Sans font, so no
//! system font is needed.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use saltus::engine::watch::Unwatched;
use saltus::error::{Error, Result};
use saltus::models::jumper_floor::model::Phase;
use saltus::models::jumper_floor::run::Run;
use saltus::models::jumper_floor::sweep::Sweep;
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
        Some("png") => {
            // Drawn into memory and encoded here with the `png` crate (which plotters' own
            // file encoder wraps through `image`), so that figures need no image library.
            let mut rgb = vec![0u8; 3 * SIZE.0 as usize * SIZE.1 as usize];
            let drawn = draw(BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area());
            drawn.and_then(|()| {
                let png = encode_png(&rgb, png::ColorType::Rgb)?;
                std::fs::write(path, png).map_err(|e| e.into())
            })
        }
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

/// Draws a dense scatter of small square points, `2 radius + 1` pixels wide (a bifurcation
/// diagram's hundreds of thousands of Poincare points; radius 0 is one pixel). In a PNG they are
/// pixels. In an SVG, where each would be an element
/// (about 10 MB for Fig. 6), they are one embedded PNG of the figure's size with a transparent
/// background, drawn in the same place in the drawing order (above the grid, below what is
/// drawn after), while axes, text and lines stay vector.
fn dense<'a, 'c, DB: DrawingBackend + 'a>(
    chart: &'c mut Chart<'a, DB>,
    points: impl Iterator<Item = (f64, f64)>,
    colour: RGBColor,
    radius: i32,
) -> std::result::Result<&'c mut plotters::chart::SeriesAnno<'a, DB>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let svg = RASTERS.with(|r| r.borrow().is_some());
    if !svg {
        if radius == 0 {
            return Ok(chart.draw_series(points.map(|p| Pixel::new(p, colour)))?);
        }
        let (a, b) = ((-radius, -radius), (radius + 1, radius + 1));
        return Ok(chart.draw_series(
            points.map(|p| EmptyElement::at(p) + Rectangle::new([a, b], colour.filled())),
        )?);
    }
    let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
    let mut rgba = vec![0u8; w * h * 4];
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    for p in points {
        let (cx, cy) = chart.backend_coord(&p);
        if !(xr.contains(&cx) && yr.contains(&cy)) {
            continue;
        }
        for py in cy - radius..=cy + radius {
            for px in cx - radius..=cx + radius {
                if xr.contains(&px) && yr.contains(&py) && px >= 0 && py >= 0 {
                    let i = 4 * (py as usize * w + px as usize);
                    if i + 4 <= rgba.len() {
                        rgba[i..i + 4].copy_from_slice(&[colour.0, colour.1, colour.2, 255]);
                    }
                }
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

/// A PNG of a figure-sized 8-bit image, `data` its rows of RGB or RGBA pixels.
fn encode_png(
    data: &[u8],
    colour: png::ColorType,
) -> std::result::Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, SIZE.0, SIZE.1);
    encoder.set_color(colour);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(data)?;
    writer.finish()?;
    Ok(out)
}

/// Replaces each dense layer's marker text in the SVG `text` by an `<image>` of the layer, a
/// PNG in a `data:` URL.
fn embed_rasters(
    mut text: String,
    layers: &[Vec<u8>],
) -> std::result::Result<String, Box<dyn std::error::Error>> {
    for (k, rgba) in layers.iter().enumerate() {
        let png = encode_png(rgba, png::ColorType::Rgba)?;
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

/// Tick labels: the value to 6 significant digits with trailing zeros dropped (`0`, `0.5`,
/// `10`, `2.25`: one style on every axis, none of `0.00` beside `10.0`), no `-0`, and powers of
/// ten past `1e6` and below `1e-4`.
fn tick(v: &f64) -> String {
    let v = if v.abs() < 1e-12 { 0.0 } else { *v };
    // Rounded to 6 significant digits (a tick is a multiple of its step plus rounding noise,
    // 0.30000000000000004 for 0.3), then printed in the shortest form that reads back.
    let v: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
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

/// Width in pixels of a legend drawn beside a figure ([`side_legend`]).
const SIDE_LEGEND_WIDTH: u32 = 250;

/// What a legend entry shows beside its label.
enum Swatch {
    /// A filled square (a map's colour).
    Fill(RGBColor),
    /// A dot (points).
    Dot(RGBColor),
    /// A short line.
    Line(RGBColor),
}

/// A legend in its own area beside a figure (so that it covers no data): one entry per row,
/// a label's `\n` starting a second line.
fn side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    top: i32,
    entries: &[(String, Swatch)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 18).into_font();
    let (x, mut y) = (8, top);
    for (label, swatch) in entries {
        match swatch {
            Swatch::Fill(c) => {
                area.draw(&Rectangle::new([(x, y - 7), (x + 18, y + 7)], c.filled()))?
            }
            Swatch::Dot(c) => area.draw(&Circle::new((x + 9, y), 3, c.filled()))?,
            Swatch::Line(c) => area.draw(&PathElement::new(
                vec![(x, y), (x + 18, y)],
                c.stroke_width(2),
            ))?,
        }
        for line in label.split('\n') {
            area.draw(&Text::new(line.to_string(), (x + 28, y - 10), font.clone()))?;
            y += 22;
        }
        y += 8;
    }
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
    // With both directions the up sweep is drawn wider and beneath, so that where the two agree
    // each is seen (a red point in a blue halo) and where they differ (hysteresis) both are.
    let both = !sweep.up.is_empty() && !sweep.down.is_empty();
    for (points, colour, label, radius) in [
        (
            &sweep.up,
            UP,
            if both {
                "sweep up (wide, beneath)"
            } else {
                "sweep up"
            },
            i32::from(both),
        ),
        (&sweep.down, DOWN, "sweep down", 0),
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
            radius,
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
    cont: &saltus::models::jumper_floor::continuation::Continuation,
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
    cont: &saltus::models::jumper_floor::continuation::Continuation,
    sweep: Option<&Sweep>,
    name: &str,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use saltus::analysis::section::map_n;
    use saltus::models::jumper_floor::JumperFloor;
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
                    let Ok(img) = JumperFloor::new(params)
                        .and_then(|sys| map_n(&sys, 0.0, &p.x, k, false, &Unwatched))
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
            0,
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
    cont: &saltus::models::jumper_floor::continuation::Continuation,
    value: f64,
) -> Result<saltus::models::jumper_floor::model::Params> {
    cont.config.param.apply(cont.config.base, value)
}

fn regime_colour(r: &saltus::analysis::classify::Classified) -> (RGBColor, String) {
    use saltus::analysis::classify::Classified;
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
    cfg: &saltus::models::jumper_floor::map::MapConfig,
    rows: &[Vec<saltus::models::jumper_floor::map::Cell>],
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
    cfg: &saltus::models::jumper_floor::map::MapConfig,
    rows: &[Vec<saltus::models::jumper_floor::map::Cell>],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    use saltus::models::jumper_floor::model::SweepParam;
    root.fill(&WHITE)?;
    let (x0, x1, y0, y1) = (cfg.x.from, cfg.x.to, cfg.y.from, cfg.y.to);
    let (dx, dy) = (
        (x1 - x0) / (cfg.x.n - 1) as f64,
        (y1 - y0) / (cfg.y.n - 1) as f64,
    );
    // The legend stands beside the map, not over any cell of it.
    let (map_area, legend_area) = root.split_horizontally(SIZE.0 - SIDE_LEGEND_WIDTH);
    let mut entries: Vec<(String, Swatch)> = Vec::new();
    let mut chart = panel(
        &map_area,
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
            entries.push((label, Swatch::Fill(colour)));
        }
    }
    // Admissibility boundary.
    let grid: std::collections::HashMap<(usize, usize), &saltus::models::jumper_floor::map::Cell> =
        rows.iter().flatten().map(|c| ((c.ix, c.iy), c)).collect();
    let edge = rows.iter().flatten().filter(|c| {
        [(c.ix + 1, c.iy), (c.ix, c.iy + 1)].iter().any(|k| {
            grid.get(k)
                .is_some_and(|o| o.is_admissible() != c.is_admissible())
        })
    });
    chart.draw_series(edge.map(|c| Circle::new((c.x, c.y), 1, BLACK.filled())))?;
    entries.push((
        "admissibility boundary\n(f = limit)".into(),
        Swatch::Dot(BLACK),
    ));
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
                let g = saltus::models::jumper_floor::bobbing::grazing_eta(omega, gamma).ok()?;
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
        chart.draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))?;
        entries.push(("grazing eta_g\n(closed form)".into(), Swatch::Line(BLACK)));
    }
    side_legend(&legend_area, 80, &entries)?;
    root.present()?;
    Ok(())
}

/// A basin plot: each initial condition `(z, z')` coloured by the attractor it goes to.
pub fn basin_map(
    b: &saltus::models::jumper_floor::map::Basins,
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
    b: &saltus::models::jumper_floor::map::Basins,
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

/// The colour and legend of a regime label of [`saltus::engineering::assess::RegimeReport`].
fn label_colour(label: &str) -> (RGBColor, String) {
    use saltus::analysis::classify::Classified;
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

/// What an assessment's time-history figure draws: one trace or several of each panel (a
/// structure of one mode, or several modes and points).
struct HistoryFigure<'a> {
    title: &'a str,
    subtitle: String,
    /// Time from `tau = 0`, s.
    t: &'a [f64],
    /// Displacement traces (mm) and their legends.
    displacement: Vec<(String, &'a [f64])>,
    /// Acceleration traces (m/s^2), their running RMS (Wb), and the legends of both.
    acceleration: Vec<(String, &'a [f64], String, &'a [f64])>,
    /// The Wb running-RMS limit, m/s^2.
    limit: Option<f64>,
    /// The crowd's force traces (kN, compression positive) and their legends.
    force: Vec<(String, Vec<f64>)>,
}

/// The colour of trace `i` of a panel whose first trace is `first`: then the series colours
/// ([`crate::study::SERIES`]) other than `first`.
fn trace_colour(first: RGBColor, i: usize) -> RGBColor {
    let more: Vec<RGBColor> = crate::study::SERIES
        .iter()
        .copied()
        .filter(|c| *c != first)
        .collect();
    if i == 0 {
        first
    } else {
        more[(i - 1) % more.len()]
    }
}

/// The time histories of an assessment: structure displacement (mm), acceleration (m/s^2) with
/// its 1-s running RMS (Wb) and the RMS limit, the acceleration's waveform over a few seconds
/// about its peak, and the crowd's force on the structure (kN).
pub fn assessment(a: &saltus::engineering::assess::Assessment, path: &Path) -> Result<()> {
    use saltus::engineering::assess::Quantity;
    use saltus::engineering::vibration::Weighting;
    let h = &a.histories;
    let fig = HistoryFigure {
        title: a.title.as_deref().unwrap_or(&a.file),
        subtitle: format!("structure response, jumping at {:.3} Hz", a.rate_hz),
        t: &h.t_s,
        displacement: vec![(
            "structure displacement\nfrom the standing crowd".into(),
            &h.displacement_mm,
        )],
        acceleration: vec![(
            "structure acceleration".into(),
            &h.acceleration,
            format!(
                "{:.0}-s running RMS, Wb\n(max {:.3} m/s²)",
                a.options.rms_window_s, a.vibration.max_rms_wb
            ),
            &h.rms_wb,
        )],
        limit: a
            .checks
            .iter()
            .find(|c| c.limit.quantity == Quantity::MaxRunningRms(Some(Weighting::Wb)))
            .map(|c| c.limit.value),
        force: vec![(
            "the crowd's total contact\nforce on the structure".into(),
            h.crowd_force_kn.clone(),
        )],
    };
    render(
        path,
        |root| draw_histories(root, &fig),
        |root| draw_histories(root, &fig),
    )
}

/// The time histories of an assessment of several modes, as [`assessment`] draws one mode's:
/// each mode's displacement, each point's acceleration with its 1-s running RMS (Wb) and the
/// RMS limit, the waveform about the largest peak of any point, and the crowd's force on each
/// mode (kN).
pub fn modal_assessment(
    a: &saltus::engineering::modes::ModalAssessment,
    path: &Path,
) -> Result<()> {
    use saltus::engineering::assess::Quantity;
    use saltus::engineering::vibration::Weighting;
    let h = &a.histories;
    let fig = HistoryFigure {
        title: a.title.as_deref().unwrap_or(&a.file),
        subtitle: format!(
            "{} modes, {} points, jumping at {:.3} Hz",
            h.displacement_mm.len(),
            a.points.len(),
            a.rate_hz
        ),
        t: &h.t_s,
        displacement: h
            .displacement_mm
            .iter()
            .enumerate()
            .map(|(j, w)| (format!("mode {} displacement", j + 1), w.as_slice()))
            .collect(),
        acceleration: a
            .points
            .iter()
            .zip(h.acceleration.iter().zip(&h.rms_wb))
            .map(|(p, (acc, rms))| {
                (
                    format!("acceleration at {}", p.name),
                    acc.as_slice(),
                    format!(
                        "{}: acceleration, its {:.0}-s\nRMS Wb (max {:.3} m/s²)",
                        p.name, a.options.rms_window_s, p.vibration.max_rms_wb
                    ),
                    rms.as_slice(),
                )
            })
            .collect(),
        limit: a
            .options
            .limits
            .iter()
            .find(|l| l.quantity == Quantity::MaxRunningRms(Some(Weighting::Wb)))
            .map(|l| l.value),
        force: h
            .crowd_force_n
            .iter()
            .enumerate()
            .map(|(j, f)| {
                (
                    format!("the crowd's force\non mode {}", j + 1),
                    f.iter().map(|x| -1e-3 * x).collect(),
                )
            })
            .collect(),
    };
    render(
        path,
        |root| draw_histories(root, &fig),
        |root| draw_histories(root, &fig),
    )
}

/// Each of `traces` (its legend and values against `t`) as its envelope in [`trace_colour`] of
/// `first`, one pixel wide; the legend's entries.
fn draw_traces<'a, 'b, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    t: &[f64],
    traces: impl Iterator<Item = (&'b String, &'b [f64])>,
    first: RGBColor,
    bins: usize,
) -> std::result::Result<Vec<(String, Swatch)>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let mut entries = Vec::new();
    for (i, (label, v)) in traces.enumerate() {
        let colour = trace_colour(first, i);
        c.draw_series(LineSeries::new(
            envelope(t, v, bins),
            colour.stroke_width(1),
        ))?;
        entries.push((label.clone(), Swatch::Line(colour)));
    }
    Ok(entries)
}

fn draw_histories<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &HistoryFigure<'_>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let t = fig.t;
    let root = headed(&root, fig.title, &fig.subtitle)?;
    // The legends stand beside the panels, not over the data.
    let (plots, legend_area) = root.split_horizontally(SIZE.0 - SIDE_LEGEND_WIDTH);
    let panels = plots.split_evenly((4, 1));
    let panel_height = plots.dim_in_pixel().1 as i32 / 4;
    // `t_s` counts from `tau = 0`: the window starts after the transient, at `t0`.
    let t0 = t.first().copied().unwrap_or(0.0);
    let t1 = t.last().copied().unwrap_or(t0 + 1.0);
    let bins = 1500;
    // Displacement.
    let (lo, hi) = range(fig.displacement.iter().flat_map(|(_, v)| v.iter().copied()));
    let mut c = panel(&panels[0], None, t0..t1, lo..hi)?;
    mesh(&mut c, "time (s)", "displacement (mm)", true)?;
    let traces = fig.displacement.iter().map(|(l, v)| (l, *v));
    let entries = draw_traces(&mut c, t, traces, FLOOR, bins)?;
    side_legend(&legend_area, 20, &entries)?;
    // Acceleration with the running RMS and the limit.
    let limit = fig.limit;
    let (mut lo, mut hi) = range(
        fig.acceleration
            .iter()
            .flat_map(|(_, v, _, _)| v.iter().copied()),
    );
    if let Some(l) = limit {
        lo = lo.min(-1.1 * l);
        hi = hi.max(1.1 * l);
    }
    let mut c = panel(&panels[1], None, t0..t1, lo..hi)?;
    mesh(&mut c, "time (s)", "acceleration (m/s²)", true)?;
    // One trace: the acceleration and its RMS (black) in the legend; several: one entry a
    // trace, its RMS drawn in its colour (the legend would not fit beside the panel).
    let several = fig.acceleration.len() > 1;
    let mut entries = Vec::new();
    for (i, (label, v, _, _)) in fig.acceleration.iter().enumerate() {
        let colour = trace_colour(BODY, i);
        c.draw_series(LineSeries::new(
            envelope(t, v, bins),
            colour.mix(0.6).stroke_width(1),
        ))?;
        if !several {
            entries.push((label.clone(), Swatch::Line(colour)));
        }
    }
    for (i, (_, _, label, rms)) in fig.acceleration.iter().enumerate() {
        let colour = if several {
            trace_colour(BODY, i)
        } else {
            BLACK
        };
        c.draw_series(LineSeries::new(
            envelope(t, rms, bins),
            colour.stroke_width(2),
        ))?;
        entries.push((label.clone(), Swatch::Line(colour)));
    }
    if let Some(l) = limit {
        c.draw_series(LineSeries::new([(t0, l), (t1, l)], FORCE.stroke_width(2)))?;
        entries.push((format!("RMS limit {l} m/s²"), Swatch::Line(FORCE)));
    }
    side_legend(&legend_area, panel_height + 20, &entries)?;
    // The acceleration's waveform, which the whole event squeezes into a band: a window of
    // ZOOM_S seconds about the largest value of any trace.
    let (peak_trace, peak, _) = fig
        .acceleration
        .iter()
        .enumerate()
        .flat_map(|(j, (_, v, _, _))| v.iter().enumerate().map(move |(i, x)| (j, i, x.abs())))
        .fold(
            (0, 0, 0.0_f64),
            |(bj, bi, m), (j, i, v)| {
                if v > m { (j, i, v) } else { (bj, bi, m) }
            },
        );
    let tp = t.get(peak).copied().unwrap_or(t0);
    let (za, zb) = if t1 - t0 <= ZOOM_S {
        (t0, t1)
    } else {
        let a0 = (tp - ZOOM_S / 2.0).clamp(t0, t1 - ZOOM_S);
        (a0, a0 + ZOOM_S)
    };
    let in_zoom = |v: &[f64]| -> Vec<(f64, f64)> {
        t.iter()
            .zip(v)
            .filter(|(t, _)| **t >= za && **t <= zb)
            .map(|(t, v)| (*t, *v))
            .collect()
    };
    let windows: Vec<Vec<(f64, f64)>> = fig
        .acceleration
        .iter()
        .map(|(_, v, _, _)| in_zoom(v))
        .collect();
    let (lo, hi) = range(windows.iter().flat_map(|w| w.iter().map(|p| p.1)));
    let mut c = panel(&panels[2], None, za..zb, lo..hi)?;
    mesh(&mut c, "time (s)", "acceleration (m/s²)", true)?;
    for (i, window) in windows.into_iter().enumerate() {
        c.draw_series(LineSeries::new(
            window,
            trace_colour(BODY, i).stroke_width(1),
        ))?;
    }
    let zoom_label = if fig.acceleration.len() == 1 {
        format!("acceleration, the {ZOOM_S:.0} s\nabout its peak")
    } else {
        format!(
            "acceleration, the {ZOOM_S:.0} s\nabout the peak ({})",
            fig.acceleration[peak_trace]
                .0
                .trim_start_matches("acceleration ")
        )
    };
    side_legend(
        &legend_area,
        2 * panel_height + 20,
        &[(zoom_label, Swatch::Line(BODY))],
    )?;
    // Crowd force.
    let (lo, hi) = range(fig.force.iter().flat_map(|(_, v)| v.iter().copied()));
    let mut c = panel(&panels[3], None, t0..t1, lo.min(0.0)..hi)?;
    mesh(&mut c, "time (s)", "crowd force (kN)", true)?;
    let traces = fig.force.iter().map(|(l, v)| (l, v.as_slice()));
    let entries = draw_traces(&mut c, t, traces, FORCE, bins)?;
    side_legend(&legend_area, 3 * panel_height + 20, &entries)?;
    root.present()?;
    Ok(())
}

/// Length of the assessment figure's zoomed window of the acceleration, in seconds.
const ZOOM_S: f64 = 4.0;

/// A figure's heading: `title` (shrunk to fit the width, else cut with an ellipsis, never
/// clipped at both ends) over a smaller `subtitle`; returns the area below it.
fn headed<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
) -> std::result::Result<DrawingArea<DB, Shift>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let (head, body) = root.split_vertically(64);
    let width = SIZE.0 - 40;
    let mut size = 26.0;
    let mut text = title.to_string();
    let fits = |t: &str, size: f64| -> std::result::Result<bool, Box<dyn std::error::Error>> {
        let style: TextStyle = ("sans-serif", size).into();
        Ok(head.estimate_text_size(t, &style)?.0 <= width)
    };
    while size > 16.0 && !fits(&text, size)? {
        size -= 2.0;
    }
    while text.chars().count() > 1 && !fits(&text, size)? {
        let keep = text.chars().count().saturating_sub(2);
        text = text.chars().take(keep).collect::<String>() + "…";
    }
    for (line, font_size, y) in [(text.as_str(), size, 6), (subtitle, 18.0, 38)] {
        let style: TextStyle = ("sans-serif", font_size).into();
        let w = head.estimate_text_size(line, &style)?.0;
        let x = (SIZE.0.saturating_sub(w) / 2) as i32;
        head.draw(&Text::new(line.to_string(), (x, y), style))?;
    }
    Ok(body)
}

/// Dashed vertical lines where a harmonic of the beat meets the occupied structure's mode.
/// Returns whether any was drawn.
fn resonance_lines<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    d: &SweepData,
    x0: f64,
    x1: f64,
    hi: f64,
) -> std::result::Result<bool, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let mut any = false;
    for &hz in d.resonances.iter().filter(|&&hz| hz >= x0 && hz <= x1) {
        c.draw_series(DashedLineSeries::new(
            [(hz, 0.0), (hz, hi)],
            6,
            4,
            RESONANCE.stroke_width(2),
        ))?;
        any = true;
    }
    Ok(any)
}

/// The words and unit of a sweep's parameter for an axis (`jump_hz` -> "jumping rate (Hz)");
/// a model parameter keeps its symbol.
fn sweep_axis_label(name: &str) -> String {
    match name {
        "jump_hz" | "rate_hz" => "jumping rate (Hz)".into(),
        "structure_hz" => "structure frequency (Hz)".into(),
        "structure_damping" => "structure damping ratio".into(),
        other => other.into(),
    }
}

/// `c` mixed with white: the colour a fill of opacity `alpha` shows on a white page.
fn mix_white(c: RGBColor, alpha: f64) -> RGBColor {
    let m = |v: u8| (255.0 - alpha * (255.0 - f64::from(v))).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// An assessment sweep: the largest 1-s running RMS acceleration (Wb and unweighted) with the
/// limit, and group 1's DLFs and drop-out ratio, against the parameter, with the regime shaded.
pub fn assessment_sweep(
    s: &saltus::engineering::assess::Sweep,
    x_label: &str,
    path: &Path,
) -> Result<()> {
    let wb: Vec<f64> = s.rows.iter().map(|r| r.vibration.max_rms_wb).collect();
    let un: Vec<f64> = s.rows.iter().map(|r| r.vibration.max_rms).collect();
    let d = SweepData {
        xs: s.rows.iter().map(|r| r.value).collect(),
        regimes: s.rows.iter().map(|r| r.regime.label.clone()).collect(),
        rms: vec![
            ("RMS, unweighted".into(), un, FLOOR, 2),
            ("RMS, Wb-weighted".into(), wb, BODY, 3),
        ],
        limit: wb_limit(&s.limits),
        resonances: s.resonances.iter().map(|r| r.1).collect(),
        resonance_label: "n × rate = occupied\nstructure mode (n = 1..4)",
        dlfs: s.rows.iter().map(|r| r.dlfs[0].clone()).collect(),
        drop_out: s
            .rows
            .iter()
            .map(|r| r.drop_out[0].first().copied())
            .collect(),
    };
    draw_sweep_data(&d, x_label, path)
}

/// The assessment sweep of a scenario of several modes
/// ([`saltus::engineering::modal_sweep::sweep`]), as [`assessment_sweep`] draws one of one
/// mode: the upper panel has the largest 1-s running RMS acceleration (Wb) at each response
/// point, the resonance lines are each occupied mode's, the lower panel group 1's DLFs (none
/// where the forcing has no common period).
pub fn modal_assessment_sweep(
    s: &saltus::engineering::modal_sweep::ModalSweep,
    x_label: &str,
    path: &Path,
) -> Result<()> {
    const POINTS: [RGBColor; 6] = [
        BODY,
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    let rms = s
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                format!("RMS (Wb) at {p}"),
                s.rows.iter().map(|r| r.points[i].max_rms_wb).collect(),
                POINTS[i % POINTS.len()],
                2,
            )
        })
        .collect();
    let first = |v: &Option<Vec<f64>>| v.as_ref().and_then(|d| d.first().copied());
    let d = SweepData {
        xs: s.rows.iter().map(|r| r.value).collect(),
        regimes: s.rows.iter().map(|r| r.regime.clone()).collect(),
        rms,
        limit: wb_limit(&s.limits),
        resonances: s.resonances.iter().map(|r| r.2).collect(),
        resonance_label: "n × rate = an occupied\nstructural mode (n = 1..4)",
        dlfs: s
            .rows
            .iter()
            .map(|r| r.dlfs.first().cloned().flatten().unwrap_or_default())
            .collect(),
        drop_out: s
            .rows
            .iter()
            .map(|r| r.drop_out.first().and_then(first))
            .collect(),
    };
    draw_sweep_data(&d, x_label, path)
}

/// The Wb limit of the 1-s running RMS among `limits`, if one is set.
fn wb_limit(limits: &[saltus::engineering::assess::Limit]) -> Option<f64> {
    use saltus::engineering::assess::Quantity;
    use saltus::engineering::vibration::Weighting;
    limits
        .iter()
        .find(|l| l.quantity == Quantity::MaxRunningRms(Some(Weighting::Wb)))
        .map(|l| l.value)
}

/// What an assessment sweep's figure draws, from a sweep of either kind.
struct SweepData {
    /// The swept values.
    xs: Vec<f64>,
    /// Each value's regime label.
    regimes: Vec<String>,
    /// The upper panel's curves: legend label, one value per swept value, colour, width.
    rms: Vec<(String, Vec<f64>, RGBColor, u32)>,
    /// The Wb limit, if set.
    limit: Option<f64>,
    /// The rates where a harmonic meets an occupied mode, Hz.
    resonances: Vec<f64>,
    /// Their legend entry.
    resonance_label: &'static str,
    /// Group 1's DLFs at each value (empty where there are none).
    dlfs: Vec<Vec<f64>>,
    /// Group 1's first drop-out ratio at each value.
    drop_out: Vec<Option<f64>>,
}

fn draw_sweep_data(d: &SweepData, x_label: &str, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_assessment_sweep(root, d, x_label),
        |root| draw_assessment_sweep(root, d, x_label),
    )
}

fn draw_assessment_sweep<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    s: &SweepData,
    x_label: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let x_label = sweep_axis_label(x_label);
    let x_label = x_label.as_str();
    let root = root.titled(
        &format!("assessment sweep over {x_label}"),
        ("sans-serif", 26),
    )?;
    // The legends stand beside the panels, not over the data.
    let (plots, legend_area) = root.split_horizontally(SIZE.0 - SIDE_LEGEND_WIDTH);
    let panels = plots.split_evenly((2, 1));
    let panel_height = plots.dim_in_pixel().1 as i32 / 2;
    let axis = sweep_axis(s, x_label);
    let mut regimes = regime_entries(&axis.bands);
    let mut entries = sweep_rms_panel(&panels[0], s, &axis)?;
    entries.append(&mut regimes);
    side_legend(&legend_area, 60, &entries)?;
    let entries = sweep_dlf_panel(&panels[1], s, &axis)?;
    side_legend(&legend_area, panel_height + 20, &entries)?;
    root.present()?;
    Ok(())
}

/// A regime band of an assessment sweep: `[a, b]` on the x axis, its colour and its label.
type Band = (f64, f64, RGBColor, String);

/// The x axis shared by an assessment sweep's panels.
struct SweepAxis<'a> {
    /// The axis label.
    label: &'a str,
    /// The swept values.
    xs: Vec<f64>,
    /// Their range (0.5 either side of a single value).
    x0: f64,
    x1: f64,
    /// Each value's regime band, to the half-way points to its neighbours.
    bands: Vec<Band>,
}

/// The [`SweepAxis`] of the sweep `s`: its values, their range and each value's regime band.
fn sweep_axis<'a>(s: &SweepData, label: &'a str) -> SweepAxis<'a> {
    let xs: Vec<f64> = s.xs.clone();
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
    let bands: Vec<Band> = (0..xs.len())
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
            let (c, l) = label_colour(&s.regimes[i]);
            (a, b, c, l)
        })
        .collect();
    SweepAxis {
        label,
        xs,
        x0,
        x1,
        bands,
    }
}

/// Shades each regime band of `bands` over `[lo, hi]` on the chart `c`.
fn shade_bands<DB: DrawingBackend>(
    c: &mut Chart<'_, DB>,
    bands: &[Band],
    lo: f64,
    hi: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    for (a, b, colour, _) in bands {
        c.draw_series(std::iter::once(Rectangle::new(
            [(*a, lo), (*b, hi)],
            colour.mix(0.18).filled(),
        )))?;
    }
    Ok(())
}

/// The legend's entries of the regimes of `bands`, each once, in order of first appearance.
fn regime_entries(bands: &[Band]) -> Vec<(String, Swatch)> {
    let mut regimes: Vec<(String, Swatch)> = Vec::new();
    for (_, _, colour, label) in bands {
        let label = format!("regime: {label}");
        if !regimes.iter().any(|(l, _)| *l == label) {
            regimes.push((label, Swatch::Fill(mix_white(*colour, 0.4))));
        }
    }
    regimes
}

/// The upper panel of an assessment sweep: the largest 1-s running RMS acceleration,
/// unweighted and Wb-weighted, against the swept value, with the Wb limit where one is set
/// and the resonance lines; returns its legend's entries.
fn sweep_rms_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &SweepData,
    axis: &SweepAxis<'_>,
) -> std::result::Result<Vec<(String, Swatch)>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let SweepAxis {
        label: x_label,
        ref xs,
        x0,
        x1,
        ref bands,
    } = *axis;
    let mut entries: Vec<(String, Swatch)> = Vec::new();
    let limit = s.limit;
    let (_, mut hi) = range(s.rms.iter().flat_map(|c| c.1.iter().copied()));
    if let Some(l) = limit {
        hi = hi.max(1.2 * l);
    }
    let mut c = panel(area, None, x0..x1, 0.0..hi)?;
    mesh(
        &mut c,
        x_label,
        "largest 1-s running RMS acceleration (m/s²)",
        true,
    )?;
    shade_bands(&mut c, bands, 0.0, hi)?;
    for (label, ys, colour, width) in &s.rms {
        c.draw_series(LineSeries::new(
            xs.iter().copied().zip(ys.iter().copied()),
            colour.stroke_width(*width),
        ))?;
        entries.push((label.clone(), Swatch::Line(*colour)));
    }
    if let Some(l) = limit {
        c.draw_series(LineSeries::new([(x0, l), (x1, l)], FORCE.stroke_width(2)))?;
        entries.push((format!("limit {l} m/s² (Wb)"), Swatch::Line(FORCE)));
    }
    if resonance_lines(&mut c, s, x0, x1, hi)? {
        entries.push((s.resonance_label.into(), Swatch::Line(RESONANCE)));
    }
    Ok(entries)
}

/// The lower panel of an assessment sweep, for group 1: the dynamic load factors of its first
/// three harmonics (body weights) and its drop-out ratio (DLF 1 here over DLF 1 on a rigid
/// floor) against the swept value, with the resonance lines; returns its legend's entries.
fn sweep_dlf_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &SweepData,
    axis: &SweepAxis<'_>,
) -> std::result::Result<Vec<(String, Swatch)>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let SweepAxis {
        label: x_label,
        ref xs,
        x0,
        x1,
        ref bands,
    } = *axis;
    let mut entries: Vec<(String, Swatch)> = Vec::new();
    let nh = s.dlfs.iter().map(Vec::len).max().unwrap_or(0);
    let dl = |j: usize| -> Vec<(f64, f64)> {
        xs.iter()
            .zip(&s.dlfs)
            .map(|(&x, d)| (x, d.get(j).copied().unwrap_or(f64::NAN)))
            .filter(|p| p.1.is_finite())
            .collect()
    };
    let (_, hi) = range(
        s.dlfs
            .iter()
            .zip(&s.drop_out)
            .flat_map(|(d, r)| d.iter().copied().chain(*r)),
    );
    let hi = hi.max(1.1);
    let mut c = panel(area, None, x0..x1, 0.0..hi)?;
    mesh(
        &mut c,
        x_label,
        "group 1: DLF (body weights), drop-out ratio",
        true,
    )?;
    shade_bands(&mut c, bands, 0.0, hi)?;
    let colours = [BODY, RGBColor(44, 160, 44), RGBColor(255, 127, 14)];
    for (j, &col) in colours.iter().enumerate().take(nh.min(3)) {
        c.draw_series(LineSeries::new(dl(j), col.stroke_width(2)))?;
        entries.push((format!("DLF, harmonic {}", j + 1), Swatch::Line(col)));
    }
    let ratio: Vec<(f64, f64)> = xs
        .iter()
        .zip(&s.drop_out)
        .map(|(&x, r)| (x, r.unwrap_or(f64::NAN)))
        .filter(|p| p.1.is_finite())
        .collect();
    c.draw_series(DashedLineSeries::new(ratio, 8, 5, BLACK.stroke_width(2)))?;
    entries.push((
        "drop-out: DLF 1 here /\nDLF 1 on a rigid floor".into(),
        Swatch::Line(BLACK),
    ));
    resonance_lines(&mut c, s, x0, x1, hi)?;
    Ok(entries)
}
