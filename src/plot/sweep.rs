//! A sweep's figure: one metric against one parameter, a series per mode (or per value of
//! another parameter): every run as a dot, the median at each parameter value as a line.

use crate::core::geometry::is_finite;

use super::frame::Frame;
use super::geometry::{Bounds, Point};
use super::panel::{self, Axes, LegendEntry, Swatch};
use super::style::Rgb;
use super::{check_size, Figure, PlotError};

/// The one panel of the sweep figure.
pub const SWEEP_PANEL: &str = "sweep";

/// Series colours, in order (repeating past the last).
const COLOURS: [Rgb; 6] = [
    Rgb::BLUE,
    Rgb::RED,
    Rgb::GREEN,
    Rgb::ORANGE,
    Rgb::PURPLE,
    Rgb::GREY,
];

/// One series: its runs and the median at each x.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSeries {
    pub label: String,
    pub runs: Vec<Point>,
    pub medians: Vec<Point>,
}

/// Draws the series on an 900 × 560 figure.
///
/// # Errors
/// `NonFinite` if a point is not finite.
pub fn sweep_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[SweepSeries],
) -> Result<Figure, PlotError> {
    let (width, height) = (900, 560);
    check_size(width, height)?;
    let mut bounds = Bounds::default();
    for s in series {
        if !s.runs.iter().chain(&s.medians).all(is_finite) {
            return Err(PlotError::NonFinite("a sweep point"));
        }
        bounds.include_all(&s.runs);
    }
    let fr = Frame::new(bounds, &[])?;
    let colour = |i: usize| COLOURS[i % COLOURS.len()];
    let legend: Vec<LegendEntry> = series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| LegendEntry::new(s.label.clone(), Swatch::Line(colour(i), 2)))
        .collect();
    panel::figure(width, height, title, |body| {
        let area = panel::with_legend(body, &legend)?;
        let (chart, map) = panel::chart(
            &area,
            &Axes {
                name: SWEEP_PANEL,
                x_label,
                y_label,
                x: fr.x,
                y: fr.y,
                equal: false,
            },
        )?;
        for (i, s) in series.iter().enumerate() {
            panel::dots(&chart, &s.runs, colour(i), 3)?;
            panel::line(&chart, &s.medians, colour(i), 2)?;
        }
        panel::frame_box(&chart, &map)?;
        Ok(vec![map])
    })
}
