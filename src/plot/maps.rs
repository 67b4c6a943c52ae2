//! Maps over the foot-angle plane (`phi1` across, `phi2` up, degrees): the workspace regions (valid, real
//! only, unreachable; paper Fig. 4), or a heat map of the torque ratio with a colour bar; both with the
//! real-solution boundary, the `det Jx = 0` curves and any gait trajectories drawn over them.

use anyhow::Result;
use linkage_core::workspace::Maps;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::contour::{zero_contour, Field, Segment};
use super::{num, Figure, FONT};
use linkage_core::{Linkage, WorkspaceReport, WorkspaceSettings};

/// What fills the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MapKind {
    /// Valid / real only / unreachable regions.
    Regions,
    /// Torque ratio over the real region; the colour scale ends at `lambda_max` (default: the 98th
    /// percentile over the valid points, so that the poles at `det Jx = 0` do not wash out the map).
    Lambda {
        /// Top of the colour scale.
        lambda_max: Option<f64>,
    },
}

/// A trajectory drawn over a map, degrees.
#[derive(Debug, Clone)]
pub struct GaitOverlay {
    /// Legend text (e.g. `ankle gait`).
    pub label: String,
    /// Second legend line (e.g. the file name).
    pub detail: String,
    /// `(phi1, phi2)` per sample, degrees.
    pub points: Vec<(f64, f64)>,
    /// Per sample: inside the workspace.
    pub inside: Vec<bool>,
    /// The same trajectory moved by the fitted mounting offset, drawn dashed.
    pub fitted: Option<FittedOverlay>,
}

/// A gait moved by its fitted mounting offset, degrees, with its legend text.
#[derive(Debug, Clone)]
pub struct FittedOverlay {
    /// `(phi1, phi2)` per sample, degrees.
    pub points: Vec<(f64, f64)>,
    /// Legend text.
    pub label: String,
    /// Second legend line.
    pub detail: String,
}

/// A map figure with everything it shows already computed.
pub struct MapFigure {
    kind: MapKind,
    title: String,
    subtitle: String,
    axis_labels: (String, String),
    report: WorkspaceReport,
    /// Smallest IK discriminant of the two chains per grid point (its zero curve is the real boundary).
    min_discriminant: Vec<f64>,
    /// Per grid point, the smallest margin of a joint to its own limit or of a servo to its travel, radians
    /// (NaN where not real): its zero curve is the valid region's edge.
    joint_margin: Vec<f64>,
    /// How the joints' limits read in the legend's three phrases (within, beyond, at): `±21°` each, or
    /// `their limits`, `its limit`, `their limits` for joints with limits of their own.
    limit_text: [String; 3],
    gaits: Vec<GaitOverlay>,
}

const VALID: RGBColor = RGBColor(49, 130, 189);
const REAL_ONLY: RGBColor = RGBColor(198, 219, 239);
const BEYOND_SERVO: RGBColor = RGBColor(253, 208, 162);
const UNREACHABLE: RGBColor = RGBColor(235, 235, 235);
const BOUNDARY: RGBColor = RGBColor(40, 40, 40);
const SINGULAR_JX: RGBColor = RGBColor(230, 85, 13);
/// The valid region's edge over the lambda map, and its legend swatch.
const VALID_EDGE: RGBColor = WHITE;
/// What a light legend line is drawn on.
const SWATCH_BACKING: RGBColor = RGBColor(90, 90, 90);
const OUTSIDE: RGBColor = RGBColor(215, 25, 28);
const GAIT_COLOURS: [RGBColor; 3] = [RGBColor(0, 0, 0), RGBColor(122, 1, 119), RGBColor(0, 109, 44)];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Swatch {
    Fill(RGBColor),
    Line(RGBColor, u32),
    /// A line on a dark backing, for a light line that the legend's white would hide.
    LineOnDark(RGBColor, u32),
    Dashed(RGBColor),
    Cross(RGBColor),
}

struct LegendEntry {
    swatch: Swatch,
    label: String,
    detail: Option<String>,
}

impl MapFigure {
    /// Evaluate `linkage` on `settings` and prepare a map.
    pub fn new(
        kind: MapKind,
        linkage: &Linkage,
        settings: &WorkspaceSettings,
        title: String,
        subtitle: String,
        axis_labels: (String, String),
        gaits: Vec<GaitOverlay>,
    ) -> Result<Self> {
        let report = linkage.workspace(settings, Maps, &())?;
        let g = settings.grid;
        let min_discriminant = (0..g.phi1.len)
            .flat_map(|i| (0..g.phi2.len).map(move |j| (i, j)))
            .map(|(i, j)| linkage.ik_discriminants(g.pose(i, j)).into_iter().fold(f64::INFINITY, f64::min))
            .collect();
        let limits = linkage.joint_limits(settings.joint_limit);
        let joint_margin = (0..g.phi1.len)
            .flat_map(|i| (0..g.phi2.len).map(move |j| (i, j)))
            .map(|(i, j)| match linkage.analyze(g.pose(i, j)) {
                Ok(p) => (0..4)
                    .map(|k| linkage_core::joint_limit_bound(limits[k]) - p.joint_angles[k])
                    // A linear actuator's margin (mm) over its lever arm (mm): radians of foot turn, as the
                    // joints' and the servos' margins are, so that the contour's place within a cell is not
                    // set by a length.
                    .chain(
                        linkage.servo_margins(p.alpha).into_iter().zip(linkage.lambda_scales()).map(|(m, rho)| m / rho),
                    )
                    .fold(f64::INFINITY, f64::min)
                    .min(1e3),
                Err(_) => f64::NAN,
            })
            .collect();
        let limit_text = if limits.iter().all(|l| *l == limits[0]) {
            if limits[0].is_finite() {
                [0, 1, 2].map(|_| format!("±{}°", num(limits[0].to_degrees())))
            } else {
                ["(no limit)", "(no limit)", "(no limit)"].map(String::from)
            }
        } else {
            ["their limits", "its limit", "their limits"].map(String::from)
        };
        Ok(Self { kind, title, subtitle, axis_labels, report, min_discriminant, joint_margin, limit_text, gaits })
    }

    fn field<'a>(&self, values: &'a [f64]) -> Field<'a> {
        let g = self.report.settings.grid;
        Field {
            values,
            nx: g.phi1.len,
            ny: g.phi2.len,
            x0: g.phi1.min.to_degrees(),
            dx: g.phi1.step.to_degrees(),
            y0: g.phi2.min.to_degrees(),
            dy: g.phi2.step.to_degrees(),
        }
    }

    /// Curves to draw: the real boundary, `det Jq = 0` inside the real region, `det Jx = 0`, and the edge
    /// of the valid region.
    fn curves(&self) -> (Vec<Segment>, Vec<Segment>, Vec<Segment>) {
        let maps = &self.report.maps;
        let mut boundary = zero_contour(&self.field(&self.min_discriminant));
        boundary.extend(zero_contour(&self.field(&maps.det_jq)));
        let singular = zero_contour(&self.field(&maps.det_jx));
        let valid_edge = zero_contour(&self.field(&self.joint_margin));
        (boundary, singular, valid_edge)
    }

    /// Colour scale of `lambda`: the valid points' 2nd to 98th percentile (so that the poles at
    /// `det Jx = 0` and the far corners do not wash out the workspace), or `[.., lambda_max]` if given.
    fn lambda_range(&self, lambda_max: Option<f64>) -> (f64, f64) {
        let maps = &self.report.maps;
        let mut values: Vec<f64> =
            maps.lambda.iter().zip(&maps.valid).filter(|(l, v)| **v && l.is_finite()).map(|(l, _)| *l).collect();
        if values.is_empty() {
            values = maps.lambda.iter().copied().filter(|l| l.is_finite()).collect();
        }
        values.sort_by(f64::total_cmp);
        let pick = |q: f64| values.get(((values.len() as f64 - 1.0) * q).round() as usize).copied();
        let lo = pick(0.02).unwrap_or(0.0);
        let hi = lambda_max.or(pick(0.98)).unwrap_or(1.0);
        if hi > lo {
            (lo, hi)
        } else {
            (hi.min(lo) * 0.5, hi.max(lo) * 1.5 + 1e-9)
        }
    }

    /// Cells as rectangles, runs of equal colour along `phi2` merged (keeps SVG files small).
    fn cells(&self, colour_of: impl Fn(usize) -> RGBColor) -> Vec<Rectangle<(f64, f64)>> {
        let g = self.report.settings.grid;
        let (hx, hy) = (g.phi1.step.to_degrees() / 2.0, g.phi2.step.to_degrees() / 2.0);
        let mut out = Vec::new();
        for i in 0..g.phi1.len {
            let x = g.phi1.value(i).to_degrees();
            let mut j = 0;
            while j < g.phi2.len {
                let c = colour_of(i * g.phi2.len + j);
                let mut k = j;
                while k + 1 < g.phi2.len && colour_of(i * g.phi2.len + k + 1) == c {
                    k += 1;
                }
                let (y0, y1) = (g.phi2.value(j).to_degrees() - hy, g.phi2.value(k).to_degrees() + hy);
                out.push(Rectangle::new([(x - hx, y0), (x + hx, y1)], c.filled()));
                j = k + 1;
            }
        }
        out
    }
}

fn viridis(v: f64, lo: f64, hi: f64) -> RGBColor {
    // Quantised to 128 levels so that neighbouring cells of one colour merge.
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    ViridisRGB::get_color((t * 127.0).round() / 127.0)
}

/// The legend entry of the valid region's edge on the lambda map: the line's own colour.
fn valid_edge_entry(at: &str) -> LegendEntry {
    LegendEntry {
        swatch: Swatch::LineOnDark(VALID_EDGE, 2),
        label: "edge of valid region".into(),
        detail: Some(format!("(white) joints at {at}")),
    }
}

fn segments<'a>(segs: &'a [Segment], style: ShapeStyle) -> impl Iterator<Item = PathElement<(f64, f64)>> + 'a {
    segs.iter().map(move |s| PathElement::new(vec![s[0], s[1]], style))
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[LegendEntry]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let text = (FONT, 15).into_font().color(&BLACK);
    let small = (FONT, 12).into_font().color(&RGBColor(90, 90, 90));
    let mut y = 8;
    for e in entries {
        let cy = y + 9;
        match e.swatch {
            Swatch::Fill(c) => area.draw(&Rectangle::new([(6, cy - 7), (30, cy + 7)], c.filled()))?,
            Swatch::Line(c, w) => area.draw(&PathElement::new(vec![(6, cy), (30, cy)], c.stroke_width(w)))?,
            Swatch::LineOnDark(c, w) => {
                area.draw(&Rectangle::new([(6, cy - 5), (30, cy + 5)], SWATCH_BACKING.filled()))?;
                area.draw(&PathElement::new(vec![(8, cy), (28, cy)], c.stroke_width(w)))?;
            }
            Swatch::Dashed(c) => {
                for x in [6, 17] {
                    area.draw(&PathElement::new(vec![(x, cy), (x + 7, cy)], c.stroke_width(2)))?;
                }
            }
            Swatch::Cross(c) => area.draw(&Cross::new((18, cy), 5, c.stroke_width(2)))?,
        }
        area.draw_text(&e.label, &text.pos(Pos::new(HPos::Left, VPos::Center)), (38, cy))?;
        y += 24;
        if let Some(d) = &e.detail {
            area.draw_text(d, &small.pos(Pos::new(HPos::Left, VPos::Center)), (38, y + 1))?;
            y += 18;
        }
    }
    Ok(())
}

impl Figure for MapFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (w, _) = root.dim_in_pixel();
        let body = super::page_with_header(root, &self.title, &self.subtitle)?;
        let panel_w = (w * 3 / 10).clamp(190, 280);
        let (main, panel) = body.split_horizontally(w - panel_w);

        let g = self.report.settings.grid;
        let (hx, hy) = (g.phi1.step.to_degrees() / 2.0, g.phi2.step.to_degrees() / 2.0);
        let x_range = (g.phi1.min.to_degrees() - hx)..(g.phi1.value(g.phi1.len - 1).to_degrees() + hx);
        let y_range = (g.phi2.min.to_degrees() - hy)..(g.phi2.value(g.phi2.len - 1).to_degrees() + hy);
        // Equal scales on both axes (degrees against degrees): trim the main area to the grid's aspect.
        let (margin, x_label, y_label) = (12u32, 48u32, 58u32);
        let (mw, mh) = main.dim_in_pixel();
        let (pw, ph) = (mw.saturating_sub(y_label + 2 * margin) as f64, mh.saturating_sub(x_label + 2 * margin) as f64);
        let aspect = (x_range.end - x_range.start) / (y_range.end - y_range.start);
        let main = if pw > ph * aspect {
            main.split_horizontally(mw - (pw - ph * aspect) as u32).0
        } else {
            let extra = (ph - pw / aspect) as u32;
            main.margin(extra / 2, extra - extra / 2, 0, 0)
        };
        let mut chart = ChartBuilder::on(&main)
            .margin(margin)
            .x_label_area_size(x_label)
            .y_label_area_size(y_label)
            .build_cartesian_2d(x_range, y_range)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.axis_labels.0.as_str())
            .y_desc(self.axis_labels.1.as_str())
            .axis_desc_style((FONT, 16))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()?;

        let maps = &self.report.maps;
        let [within, beyond, at] = &self.limit_text;
        let mut legend = Vec::new();
        let mut lambda_scale = None;
        match self.kind {
            MapKind::Regions => {
                chart.draw_series(self.cells(|k| {
                    if maps.valid[k] {
                        VALID
                    } else if maps.beyond_servo[k] {
                        BEYOND_SERVO
                    } else if maps.real[k] {
                        REAL_ONLY
                    } else {
                        UNREACHABLE
                    }
                }))?;
                legend.push(LegendEntry {
                    swatch: Swatch::Fill(VALID),
                    label: "valid".into(),
                    detail: Some(if self.report.summary.n_beyond_servo > 0 {
                        format!("real IK, joints within {within}, servos within travel")
                    } else {
                        format!("real IK, joints within {within}")
                    }),
                });
                legend.push(LegendEntry {
                    swatch: Swatch::Fill(REAL_ONLY),
                    label: "real IK only".into(),
                    detail: Some(format!("a joint beyond {beyond}")),
                });
                if self.report.summary.n_beyond_servo > 0 {
                    legend.push(LegendEntry {
                        swatch: Swatch::Fill(BEYOND_SERVO),
                        label: "beyond servo travel".into(),
                        detail: Some("real IK, a servo outside its servo_range_deg".into()),
                    });
                }
            }
            MapKind::Lambda { lambda_max } => {
                let (lo, hi) = self.lambda_range(lambda_max);
                chart.draw_series(self.cells(|k| {
                    let l = maps.lambda[k];
                    if maps.real[k] && !l.is_nan() {
                        viridis(l, lo, hi)
                    } else {
                        UNREACHABLE
                    }
                }))?;
                lambda_scale = Some((lo, hi));
            }
        }
        legend.push(LegendEntry { swatch: Swatch::Fill(UNREACHABLE), label: "no real IK".into(), detail: None });

        let (boundary, singular, valid_edge) = self.curves();
        if matches!(self.kind, MapKind::Lambda { .. }) {
            chart.draw_series(segments(&valid_edge, VALID_EDGE.stroke_width(2)))?;
            legend.push(valid_edge_entry(at));
        }
        chart.draw_series(segments(&boundary, BOUNDARY.stroke_width(1)))?;
        legend.push(LegendEntry {
            swatch: Swatch::Line(BOUNDARY, 1),
            label: "real-solution boundary".into(),
            detail: Some("det Jq = 0 (crank in line with rod)".into()),
        });
        chart.draw_series(segments(&singular, SINGULAR_JX.stroke_width(3)))?;
        legend.push(LegendEntry {
            swatch: Swatch::Line(SINGULAR_JX, 3),
            label: "det Jx = 0".into(),
            detail: Some(if singular.is_empty() { "(none on this grid)".into() } else { "λ unbounded".into() }),
        });

        // Samples beyond the plotted range are left out (plotters would pin them to the frame).
        let (xr, yr) = (chart.x_range(), chart.y_range());
        let shown = |p: &(f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
        let mut n_outside = 0;
        let mut n_hidden = 0;
        for (k, gait) in self.gaits.iter().enumerate() {
            let colour = GAIT_COLOURS[k % GAIT_COLOURS.len()];
            for piece in gait.points.split(|p| !shown(p)) {
                chart.draw_series(LineSeries::new(piece.iter().copied(), colour.stroke_width(2)))?;
            }
            n_hidden += gait.points.iter().filter(|p| !shown(p)).count();
            if let Some(first) = gait.points.first().filter(|p| shown(p)) {
                chart.draw_series(std::iter::once(Circle::new(*first, 4, colour.filled())))?;
            }
            legend.push(LegendEntry {
                swatch: Swatch::Line(colour, 2),
                label: gait.label.clone(),
                detail: Some(gait.detail.clone()),
            });
            if let Some(f) = &gait.fitted {
                for piece in f.points.split(|p| !shown(p)) {
                    chart.draw_series(DashedLineSeries::new(piece.iter().copied(), 6, 4, colour.stroke_width(2)))?;
                }
                legend.push(LegendEntry {
                    swatch: Swatch::Dashed(colour),
                    label: f.label.clone(),
                    detail: Some(f.detail.clone()),
                });
            }
        }
        for gait in &self.gaits {
            let outside: Vec<(f64, f64)> =
                gait.points.iter().zip(&gait.inside).filter(|(_, i)| !**i).map(|(p, _)| *p).collect();
            n_outside += outside.len();
            chart.draw_series(outside.into_iter().filter(shown).map(|p| Cross::new(p, 4, OUTSIDE.stroke_width(2))))?;
        }
        if n_hidden > 0 {
            legend.push(LegendEntry {
                swatch: Swatch::Fill(WHITE),
                label: format!("{n_hidden} samples beyond the plot"),
                detail: Some("widen it with --range".into()),
            });
        }
        if !self.gaits.is_empty() {
            let total: usize = self.gaits.iter().map(|g| g.points.len()).sum();
            legend.push(LegendEntry {
                swatch: Swatch::Cross(OUTSIDE),
                label: "sample outside".into(),
                detail: Some(format!("{n_outside} of {total}; dot = first sample")),
            });
        }

        let legend_area = if let Some((lo, hi)) = lambda_scale {
            let (_, ph) = panel.dim_in_pixel();
            let (bar_area, rest) = panel.split_vertically(ph / 2);
            let mut cb = ChartBuilder::on(&bar_area)
                .margin_top(12)
                .margin_left(8)
                .margin_right(8)
                .y_label_area_size(0)
                .right_y_label_area_size(60)
                .build_cartesian_2d(0.0..1.0, lo..hi)?;
            cb.configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_labels(8)
                .y_label_formatter(&|v| format!("{v:.3}"))
                .label_style((FONT, 13))
                .y_desc("λ = |T_M| / |T_a|")
                .axis_desc_style((FONT, 15))
                .draw()?;
            let steps = 128;
            let dv = (hi - lo) / steps as f64;
            cb.draw_series((0..steps).map(|k| {
                let v0 = lo + k as f64 * dv;
                Rectangle::new([(0.0, v0), (1.0, v0 + dv)], viridis(v0 + dv / 2.0, lo, hi).filled())
            }))?;
            cb.draw_series(std::iter::once(Rectangle::new([(0.0, lo), (1.0, hi)], BLACK.stroke_width(1))))?;
            legend.insert(
                0,
                LegendEntry {
                    swatch: Swatch::Fill(viridis(hi, lo, hi)),
                    label: format!("λ ≥ {hi:.3}"),
                    detail: Some(format!("and dark: λ ≤ {lo:.3}")),
                },
            );
            rest
        } else {
            panel.margin(12, 0, 0, 0)
        };
        draw_legend(&legend_area, &legend)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The swatch of the valid region's edge is the colour the edge is drawn in (white), on a backing
    /// that shows it; it was grey while the line was white.
    #[test]
    fn valid_edge_swatch_matches_the_line() {
        let e = valid_edge_entry("±21°");
        assert_eq!(e.swatch, Swatch::LineOnDark(VALID_EDGE, 2));
        assert_eq!(VALID_EDGE, WHITE);
        assert_ne!(SWATCH_BACKING, WHITE);
    }
}
