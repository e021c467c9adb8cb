//! Line charts of the learning curves (`--plot FILE.png`), with plotters: behind the
//! default-on `plots` feature, so an `inhand` built without it links no plotting stack.

use crate::output::Failure;
use plotters::prelude::*;

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Okabe and Ito's colour-blind-safe palette (black last: it is the axes' colour).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x00, 0x00), // black
];

const PANEL_SIZE: (u32, u32) = (1000, 560);

use super::figure::Panel;

/// What the plotting backend said when a figure could not be drawn or written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
struct DrawError(String);

/// A titled figure of panels stacked vertically, sharing the x label, as PNG or SVG by
/// the file's extension; says on stderr which file it wrote when stderr is a terminal.
pub fn draw(path: &str, title: &str, x_label: &str, panels: &[Panel]) -> Result<(), Failure> {
    let fail = |e: DrawError| Failure::other(format!("--plot {path}: {e}"));
    let extension = std::path::Path::new(path)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let size = (PANEL_SIZE.0, PANEL_SIZE.1 * panels.len().max(1) as u32 + 50);
    match extension.as_deref() {
        Some("png") => {
            load_font()?;
            figure(
                BitMapBackend::new(path, size).into_drawing_area(),
                title,
                x_label,
                panels,
            )
            .map_err(fail)?
        }
        Some("svg") => {
            load_font()?;
            figure(
                SVGBackend::new(path, size).into_drawing_area(),
                title,
                x_label,
                panels,
            )
            .map_err(fail)?
        }
        _ => {
            return Err(
                Failure::input(format!("--plot {path}: give a file name ending in .png or .svg"))
                    .about("plot"),
            );
        }
    }
    // For a person at a terminal; a script has the file name it passed.
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        eprintln!("inhand: wrote {path}");
    }
    Ok(())
}

fn load_font() -> Result<(), Failure> {
    let font = std::fs::read(FONT).map_err(|e| {
        Failure::other(format!(
            "--plot needs the DejaVu fonts ({FONT}: {e}); install fonts-dejavu-core"
        ))
    })?;
    let font: &'static [u8] = Box::leak(font.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, font)
        .map_err(|_| Failure::other("the font could not be loaded"))
}

fn figure<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> Result<(), DrawError> {
    let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(fail)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(fail)?;
    for (panel, area) in panels.iter().zip(root.split_evenly((panels.len().max(1), 1))) {
        chart(&area, x_label, panel)?;
    }
    root.present().map_err(fail)
}

fn chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    x_label: &str,
    panel: &Panel,
) -> Result<(), DrawError> {
    let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    let xs = panel.series.iter().flat_map(|c| c.points.iter().map(|p| p.0));
    let x_max = xs.fold(1.0, f64::max);
    let ys = panel
        .series
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1).chain(c.band.iter().map(|b| b.2)));
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let (y_min, y_max) = if panel.from_zero || !lo.is_finite() {
        (0.0, hi.max(0.0) * 1.05 + 1e-9)
    } else {
        let pad = (hi - lo).max(1e-9) * 0.05;
        (lo - pad, hi + pad)
    };
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, y_min..y_max)
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label.as_str())
        .x_labels(8)
        // Observation and trial counts are integers: no "80000.0" cut at the edge.
        .x_label_formatter(&|x| format!("{}", x.round() as i64))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(fail)?;
    for (i, series) in panel.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()].to_rgba();
        if !series.band.is_empty() {
            // The band: the upper edge left to right, the lower edge back.
            let outline: Vec<(f64, f64)> = series
                .band
                .iter()
                .map(|b| (b.0, b.2))
                .chain(series.band.iter().rev().map(|b| (b.0, b.1)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(outline, color.mix(0.2).filled())))
                .map_err(fail)?;
        }
        chart
            .draw_series(LineSeries::new(
                series.points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(fail)?
            .label(series.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(legend_corner(panel, x_max, y_min, y_max))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(fail)?;
    Ok(())
}

/// The corner of the panel that the curves pass through least, for the legend.
fn legend_corner(panel: &Panel, x_max: f64, y_min: f64, y_max: f64) -> SeriesLabelPosition {
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerLeft, false, false),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::UpperLeft, false, true),
    ];
    let span = (y_max - y_min).max(1e-12);
    let crowding = |right: bool, upper: bool| {
        panel
            .series
            .iter()
            .flat_map(|s| {
                s.points
                    .iter()
                    .copied()
                    .chain(s.band.iter().flat_map(|b| [(b.0, b.1), (b.0, b.2)]))
            })
            .filter(|&(x, y)| {
                let (fx, fy) = (x / x_max, (y - y_min) / span);
                (if right { fx > 0.45 } else { fx < 0.55 }) && (if upper { fy > 0.55 } else { fy < 0.45 })
            })
            .count()
    };
    corners
        .into_iter()
        .min_by_key(|&(_, right, upper)| crowding(right, upper))
        .map_or(SeriesLabelPosition::UpperRight, |c| c.0)
}
