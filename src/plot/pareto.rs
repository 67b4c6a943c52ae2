//! The workspace/cost trade-off: optimum `eta` against the constraint `W_min` (paper section 5), with the
//! paper's designs as evaluated by this model for reference.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Figure, FONT};

/// One optimum of the front.
#[derive(Debug, Clone)]
pub struct FrontPoint {
    /// The constraint.
    pub w_min: f64,
    /// The optimum's workspace ratio.
    pub w: f64,
    /// The optimum's cost.
    pub eta: f64,
    /// `(A, C, L2)`, mm.
    pub design: [f64; 3],
}

/// A labelled reference design.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Legend / point label.
    pub label: String,
    /// Its `W`.
    pub w: f64,
    /// Its `eta`.
    pub eta: f64,
}

/// The Pareto figure.
pub struct ParetoFigure {
    /// Title line.
    pub title: String,
    /// Second line.
    pub subtitle: String,
    /// Optima, sorted by `W_min`.
    pub front: Vec<FrontPoint>,
    /// The paper's designs, for comparison.
    pub references: Vec<Reference>,
}

const FRONT: RGBColor = RGBColor(49, 130, 189);
const REFERENCE: RGBColor = RGBColor(230, 85, 13);

impl Figure for ParetoFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let body = super::page_with_header(root, &self.title, &self.subtitle)?;

        let xs = self.front.iter().flat_map(|p| [p.w_min, p.w]).chain(self.references.iter().map(|r| r.w));
        let ys = self.front.iter().map(|p| p.eta).chain(self.references.iter().map(|r| r.eta));
        let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let pad = |a: f64, b: f64| {
            let d = if b > a { 0.08 * (b - a) } else { 0.05 * a.abs().max(0.1) };
            (a - d)..(b + d)
        };
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(pad(x0, x1), pad(y0, y1))?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc("workspace ratio W of the optimum (W_min where the constraint is active)")
            .y_desc("cost η = mean torque ratio over the valid poses")
            .axis_desc_style((FONT, 16))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.3}"))
            .draw()?;

        chart
            .draw_series(LineSeries::new(self.front.iter().map(|p| (p.w, p.eta)), FRONT.stroke_width(2)))?
            .label("optimum η for each W_min (at its W)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], FRONT.stroke_width(2)));
        chart.draw_series(self.front.iter().map(|p| Circle::new((p.w, p.eta), 4, FRONT.filled())))?;
        let small = (FONT, 12).into_font().color(&RGBColor(60, 60, 60));
        // The front rises to the right: labels above-left of each point stay clear of it.
        // Every point labelled up to 8 points, else every second one (and the last).
        let every = if self.front.len() > 8 { 2 } else { 1 };
        let last = self.front.len().saturating_sub(1);
        let labelled = self.front.iter().enumerate().filter(|(i, _)| i % every == 0 || *i == last).map(|(_, p)| p);
        chart.draw_series(labelled.map(|p| {
            let label = format!("A {:.1} C {:.1} L2 {:.1}", p.design[0], p.design[1], p.design[2]);
            EmptyElement::at((p.w, p.eta))
                + Text::new(label, (-6, -4), small.clone().pos(Pos::new(HPos::Right, VPos::Bottom)))
        }))?;
        let reference_text = (FONT, 13).into_font().color(&REFERENCE);
        chart
            .draw_series(self.references.iter().map(|r| Cross::new((r.w, r.eta), 6, REFERENCE.stroke_width(2))))?
            .label("the paper's designs (this model)")
            .legend(|(x, y)| Cross::new((x + 10, y), 5, REFERENCE.stroke_width(2)));
        chart.draw_series(self.references.iter().map(|r| {
            EmptyElement::at((r.w, r.eta))
                + Text::new(r.label.clone(), (8, 6), reference_text.clone().pos(Pos::new(HPos::Left, VPos::Top)))
        }))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()?;
        Ok(())
    }
}
