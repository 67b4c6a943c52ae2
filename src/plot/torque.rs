//! Servo torque against speed over a gait cycle, both servos, with the servo's envelope when given: the
//! picture a designer sizes servos with.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Figure, FONT};

/// The torque-speed figure (degrees/s and N m, firmware convention).
pub struct TorqueFigure {
    /// Title line.
    pub title: String,
    /// Second line.
    pub subtitle: String,
    /// Per servo, `(speed deg/s, torque N m)` over the samples where both exist, in time order.
    pub servos: [Vec<(f64, f64)>; 2],
    /// The servo's limits: torque (N m), speed (deg/s), and a torque-speed line (stall N m, no-load deg/s).
    pub torque_limit: Option<f64>,
    /// See [`TorqueFigure::torque_limit`].
    pub speed_limit: Option<f64>,
    /// See [`TorqueFigure::torque_limit`].
    pub line: Option<(f64, f64)>,
}

const SERVO: [RGBColor; 2] = [RGBColor(49, 130, 189), RGBColor(230, 85, 13)];
const LIMIT: RGBColor = RGBColor(90, 90, 90);

impl Figure for TorqueFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let body = super::page_with_header(root, &self.title, &self.subtitle)?;
        let points = self.servos.iter().flatten();
        let mut w_max = points.clone().fold(0.0f64, |m, p| m.max(p.0.abs()));
        let mut t_max = points.fold(0.0f64, |m, p| m.max(p.1.abs()));
        w_max = w_max.max(self.speed_limit.unwrap_or(0.0)).max(self.line.map_or(0.0, |l| l.1.min(2.0 * w_max)));
        t_max = t_max.max(self.torque_limit.unwrap_or(0.0)).max(self.line.map_or(0.0, |l| l.0.min(2.0 * t_max)));
        let (w_max, t_max) = (1.1 * w_max.max(1e-9), 1.1 * t_max.max(1e-9));
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(-w_max..w_max, -t_max..t_max)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc("servo speed, deg/s")
            .y_desc("servo torque, N m")
            .axis_desc_style((FONT, 16))
            .label_style((FONT, 14))
            .draw()?;
        for (k, pts) in self.servos.iter().enumerate() {
            let colour = SERVO[k];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
                .label(format!("servo {}", k + 1))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        if let (Some(t), Some(w)) = (self.torque_limit, self.speed_limit) {
            let corners = vec![(-w, -t), (w, -t), (w, t), (-w, t), (-w, -t)];
            chart
                .draw_series(LineSeries::new(corners, LIMIT.stroke_width(1)))?
                .label(format!("servo limits: {t} N m, {w} deg/s"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(1)));
        } else if let Some(t) = self.torque_limit {
            chart
                .draw_series(DashedLineSeries::new(vec![(-w_max, t), (w_max, t)], 6, 4, LIMIT.into()))?
                .label(format!("torque limit {t} N m"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(1)));
            chart.draw_series(DashedLineSeries::new(vec![(-w_max, -t), (w_max, -t)], 6, 4, LIMIT.into()))?;
        } else if let Some(w) = self.speed_limit {
            chart
                .draw_series(DashedLineSeries::new(vec![(w, -t_max), (w, t_max)], 6, 4, LIMIT.into()))?
                .label(format!("speed limit {w} deg/s"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(1)));
            chart.draw_series(DashedLineSeries::new(vec![(-w, -t_max), (-w, t_max)], 6, 4, LIMIT.into()))?;
        }
        if let Some((ts, w0)) = self.line {
            let diamond = vec![(0.0, ts), (w0, 0.0), (0.0, -ts), (-w0, 0.0), (0.0, ts)];
            let style = ShapeStyle { color: RGBColor(120, 120, 120).into(), filled: false, stroke_width: 1 };
            chart
                .draw_series(DashedLineSeries::new(diamond, 8, 4, style))?
                .label(format!("torque-speed line: stall {ts} N m, no load {w0} deg/s"))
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
