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
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(axis_range(xs)?, axis_range(ys)?)?;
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
        let labels: Vec<String> = self
            .front
            .iter()
            .map(|p| format!("A {:.1} C {:.1} L2 {:.1}", p.design[0], p.design[1], p.design[2]))
            .collect();
        let mut sizes = Vec::with_capacity(labels.len());
        for l in &labels {
            sizes.push(root.estimate_text_size(l, &small)?);
        }
        let anchors: Vec<(i32, i32)> = self.front.iter().map(|p| chart.backend_coord(&(p.w, p.eta))).collect();
        let (px, py) = chart.plotting_area().get_pixel_range();
        let area = LabelBox { x: px.start, y: py.start, w: px.end - px.start, h: py.end - py.start };
        let reference_text = (FONT, 13).into_font().color(&REFERENCE);
        // The paper's designs keep their labels (right-below of each cross); the front's avoid them.
        let mut taken = Vec::new();
        for r in &self.references {
            let (x, y) = chart.backend_coord(&(r.w, r.eta));
            let (w, h) = root.estimate_text_size(&r.label, &reference_text)?;
            taken.push(LabelBox { x: x + 8, y: y + 6, w: w as i32, h: h as i32 });
            taken.push(LabelBox { x: x - 6, y: y - 6, w: 12, h: 12 });
        }
        for (label, b) in labels.iter().zip(place_labels(&anchors, &sizes, area, &taken)) {
            if let Some(b) = b {
                root.draw_text(label, &small.pos(Pos::new(HPos::Left, VPos::Top)), (b.x, b.y))?;
            }
        }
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

/// A finite axis range around all `values`, padded by 8 % (or a little, for a single value).
///
/// # Errors
/// When there is no value or the span is not finite (values near `f64::MAX`: the mesh would never end).
pub fn axis_range(values: impl Iterator<Item = f64>) -> Result<std::ops::Range<f64>> {
    let (a, b) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let d = if b > a { 0.08 * (b - a) } else { 0.05 * a.abs().max(0.1) };
    let (lo, hi) = (a - d, b + d);
    if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && hi > lo) {
        anyhow::bail!("no finite axis range for values from {a} to {b}");
    }
    Ok(lo..hi)
}

/// A label's box in pixels: top-left corner and size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LabelBox {
    /// Left edge.
    pub x: i32,
    /// Top edge.
    pub y: i32,
    /// Width.
    pub w: i32,
    /// Height.
    pub h: i32,
}

impl LabelBox {
    /// Whether the two boxes share any pixel.
    pub fn overlaps(&self, o: &LabelBox) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }
    /// Whether `self` lies wholly inside `o`.
    pub fn inside(&self, o: &LabelBox) -> bool {
        self.x >= o.x && self.y >= o.y && self.x + self.w <= o.x + o.w && self.y + self.h <= o.y + o.h
    }
}

/// Where to put each point's label (`None`: left out): the first of above-left, below-right, above-right
/// and below-left of its anchor that lies inside `area` (so clear of the axes) and overlaps no label placed
/// before it, no anchor's marker and none of the boxes `taken`. Points in order; sizes in pixels.
pub fn place_labels(
    anchors: &[(i32, i32)],
    sizes: &[(u32, u32)],
    area: LabelBox,
    taken: &[LabelBox],
) -> Vec<Option<LabelBox>> {
    const GAP: i32 = 6;
    const MARKER: i32 = 5;
    let markers: Vec<LabelBox> =
        anchors.iter().map(|&(x, y)| LabelBox { x: x - MARKER, y: y - MARKER, w: 2 * MARKER, h: 2 * MARKER }).collect();
    let mut placed: Vec<LabelBox> = Vec::new();
    anchors
        .iter()
        .zip(sizes)
        .map(|(&(x, y), &(w, h))| {
            let (w, h) = (w as i32, h as i32);
            let candidates =
                [(x - GAP - w, y - GAP - h), (x + GAP, y + GAP), (x + GAP, y - GAP - h), (x - GAP - w, y + GAP)];
            let chosen = candidates
                .into_iter()
                .map(|(x, y)| LabelBox { x, y, w, h })
                .find(|b| b.inside(&area) && !placed.iter().chain(&markers).chain(taken).any(|o| b.overlaps(o)));
            if let Some(b) = chosen {
                placed.push(b);
            }
            chosen
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A crowded front (points 4 px apart along a rising line, some at the plot's edge): the labels kept
    /// overlap neither each other nor any point, stay inside the plot area, and not all are dropped.
    #[test]
    fn labels_neither_overlap_nor_leave_the_plot_area() {
        let area = LabelBox { x: 80, y: 40, w: 700, h: 500 };
        let anchors: Vec<(i32, i32)> = (0..40).map(|i| (80 + 18 * i, 540 - 12 * i)).collect();
        let sizes = vec![(130, 14); anchors.len()];
        let taken = [LabelBox { x: 300, y: 300, w: 60, h: 16 }];
        let boxes = place_labels(&anchors, &sizes, area, &taken);
        let kept: Vec<LabelBox> = boxes.iter().flatten().copied().collect();
        assert!(kept.len() >= 5, "{} labels kept", kept.len());
        for (i, a) in kept.iter().enumerate() {
            assert!(a.inside(&area), "{a:?}");
            assert!(!a.overlaps(&taken[0]), "{a:?} covers a reference's label");
            for b in &kept[i + 1..] {
                assert!(!a.overlaps(b), "{a:?} and {b:?}");
            }
            for &(x, y) in &anchors {
                assert!(
                    !a.overlaps(&LabelBox { x: x - 5, y: y - 5, w: 10, h: 10 }),
                    "{a:?} covers the point at {x}, {y}"
                );
            }
        }
    }

    #[test]
    fn axis_range_refuses_an_infinite_span() {
        assert!(axis_range([-1e308, 1e308].into_iter()).is_err());
        assert!(axis_range(std::iter::empty()).is_err());
        let r = axis_range([0.2, 0.4].into_iter()).unwrap();
        assert!(r.start < 0.2 && r.end > 0.4);
    }
}
