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

const SIZE: (u32, u32) = (1000, 650);

/// A titled line chart with labelled axes and a legend, as PNG or SVG by the file's
/// extension; says on stderr which file it wrote when stderr is a terminal.
pub fn draw(
    path: &str,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Failure> {
    let fail = |e: String| Failure::other(format!("--plot {path}: {e}"));
    let extension = std::path::Path::new(path)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("png") => {
            load_font()?;
            chart(
                BitMapBackend::new(path, SIZE).into_drawing_area(),
                title,
                x_label,
                y_label,
                curves,
            )
            .map_err(fail)?
        }
        Some("svg") => {
            load_font()?;
            chart(
                SVGBackend::new(path, SIZE).into_drawing_area(),
                title,
                x_label,
                y_label,
                curves,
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

fn chart<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let x_max = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let y_max = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .fold(0.0, f64::max)
        * 1.05
        + 1e-9;
    root.fill(&WHITE).map_err(fail)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(8)
        // Observation and trial counts are integers: no "80000.0" cut at the edge.
        .x_label_formatter(&|x| format!("{}", x.round() as i64))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(fail)?;
    for (i, (name, points)) in curves.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()].to_rgba();
        chart
            .draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(2)))
            .map_err(fail)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(fail)?;
    root.present().map_err(fail)
}
