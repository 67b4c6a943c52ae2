//! Actuator effort against speed over a gait cycle, with the actuator's envelope when given: the picture a
//! designer sizes servos (torque, N m, against deg/s) or linear actuators (force, N, against mm/s) with. A
//! linkage of one servo and one linear actuator gets one panel per kind, side by side.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Figure, FONT};

/// The effort-speed figure (firmware convention): one [`Panel`] per actuator kind of the linkage.
pub struct TorqueFigure {
    /// Title line.
    pub title: String,
    /// Second line.
    pub subtitle: String,
    /// One or two panels.
    pub panels: Vec<Panel>,
}

/// The chains of one actuator kind and their limits, in the kind's units.
pub struct Panel {
    /// `(actuator noun, effort name, its unit, speed unit)`: `("servo", "torque", "N m", "deg/s")` or
    /// `("actuator", "force", "N", "mm/s")`.
    pub units: (&'static str, &'static str, &'static str, &'static str),
    /// The chains of this kind.
    pub chains: Vec<PanelChain>,
    /// The actuator's limits: effort, speed, and an effort-speed line (stall effort, no-load speed).
    pub effort_limit: Option<f64>,
    /// See [`Panel::effort_limit`].
    pub speed_limit: Option<f64>,
    /// See [`Panel::effort_limit`].
    pub line: Option<(f64, f64)>,
}

/// One chain's curve: its label (`servo 1`, `actuator 2`), its index (for its colour) and `(speed, effort)`
/// over the samples where both exist, in time order.
pub type PanelChain = (String, usize, Vec<(f64, f64)>);

const SERVO: [RGBColor; 2] = [RGBColor(49, 130, 189), RGBColor(230, 85, 13)];
const LIMIT: RGBColor = RGBColor(90, 90, 90);

impl Figure for TorqueFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let body = super::page_with_header(root, &self.title, &self.subtitle)?;
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        for (panel, area) in self.panels.iter().zip(&areas) {
            panel.draw(area)?;
        }
        Ok(())
    }
}

impl Panel {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (noun, effort, eu, su) = self.units;
        let points = self.chains.iter().flat_map(|c| c.2.iter());
        let mut w_max = points.clone().fold(0.0f64, |m, p| m.max(p.0.abs()));
        let mut t_max = points.fold(0.0f64, |m, p| m.max(p.1.abs()));
        w_max = w_max.max(self.speed_limit.unwrap_or(0.0)).max(self.line.map_or(0.0, |l| l.1.min(2.0 * w_max)));
        t_max = t_max.max(self.effort_limit.unwrap_or(0.0)).max(self.line.map_or(0.0, |l| l.0.min(2.0 * t_max)));
        let (w_max, t_max) = (1.1 * w_max.max(1e-9), 1.1 * t_max.max(1e-9));
        let mut chart = ChartBuilder::on(area)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(-w_max..w_max, -t_max..t_max)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc(format!("{noun} speed, {su}"))
            .y_desc(format!("{noun} {effort}, {eu}"))
            .axis_desc_style((FONT, 16))
            .label_style((FONT, 14))
            .draw()?;
        for (label, k, pts) in &self.chains {
            let colour = SERVO[*k % 2];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        if let (Some(t), Some(w)) = (self.effort_limit, self.speed_limit) {
            let corners = vec![(-w, -t), (w, -t), (w, t), (-w, t), (-w, -t)];
            chart
                .draw_series(LineSeries::new(corners, LIMIT.stroke_width(1)))?
                .label(format!("{noun} limits: {t} {eu}, {w} {su}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(1)));
        } else if let Some(t) = self.effort_limit {
            chart
                .draw_series(DashedLineSeries::new(vec![(-w_max, t), (w_max, t)], 6, 4, LIMIT.into()))?
                .label(format!("{effort} limit {t} {eu}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(1)));
            chart.draw_series(DashedLineSeries::new(vec![(-w_max, -t), (w_max, -t)], 6, 4, LIMIT.into()))?;
        } else if let Some(w) = self.speed_limit {
            chart
                .draw_series(DashedLineSeries::new(vec![(w, -t_max), (w, t_max)], 6, 4, LIMIT.into()))?
                .label(format!("speed limit {w} {su}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(1)));
            chart.draw_series(DashedLineSeries::new(vec![(-w, -t_max), (-w, t_max)], 6, 4, LIMIT.into()))?;
        }
        if let Some((ts, w0)) = self.line {
            let diamond = vec![(0.0, ts), (w0, 0.0), (0.0, -ts), (-w0, 0.0), (0.0, ts)];
            let style = ShapeStyle { color: RGBColor(120, 120, 120).into(), filled: false, stroke_width: 1 };
            chart
                .draw_series(DashedLineSeries::new(diamond, 8, 4, style))?
                .label(format!("{effort}-speed line: stall {ts} {eu}, no load {w0} {su}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
        Ok(())
    }
}
