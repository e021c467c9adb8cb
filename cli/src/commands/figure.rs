//! What a figure shows (its panels and curves), apart from drawing it
//! ([`super::plot`], behind the `plots` feature): the experiments fill these either
//! way.

/// One curve of a figure: its legend (words, not flags), its points and, over several
/// seeds, the band (x, lowest, highest) drawn behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry.
    pub name: String,
    /// (x, y) of the line: one run, or the mean over seeds.
    pub points: Vec<(f64, f64)>,
    /// (x, min, max) over seeds; empty for one run.
    pub band: Vec<(f64, f64, f64)>,
}

/// One chart of a figure: its y-axis label and curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The y-axis label.
    pub y_label: String,
    /// Whether the y axis starts at 0 (distances) or fits the data (entropy).
    pub from_zero: bool,
    /// The curves, in legend order.
    pub series: Vec<Series>,
}
