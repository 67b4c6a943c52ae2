//! Drawing with plotters: PNG or SVG by the output file's extension, text from a bundled font (Noto Sans,
//! SIL Open Font License) so that no system font library is needed. Plots take degrees; they compute
//! nothing the core does not.

pub mod contour;
pub mod maps;
pub mod pareto;
mod text;
pub mod torque;

use std::path::Path;

use anyhow::{anyhow, bail, Result};
use linkage_core::error::Num;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The font family every text style here uses.
pub const FONT: &str = "sans-serif";

/// Register the bundled font under [`FONT`]. Must run before any text is laid out, for SVG too (plotters
/// measures text with the font to place labels).
fn register_fonts() -> Result<()> {
    use plotters::style::register_font;
    register_font(FONT, FontStyle::Normal, notosans::REGULAR_TTF).map_err(|_| anyhow!("bundled font is invalid"))?;
    register_font(FONT, FontStyle::Bold, notosans::BOLD_TTF).map_err(|_| anyhow!("bundled bold font is invalid"))?;
    Ok(())
}

/// A picture that can be drawn on any plotters backend.
pub trait Figure {
    /// Draw on `root` (already sized).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// White background, the title and subtitle centred in a strip at the top; the area below is returned.
pub fn page_with_header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
) -> Result<DrawingArea<DB, Shift>>
where
    DB::ErrorType: 'static,
{
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (head, body) = root.split_vertically(66);
    let centre = Pos::new(HPos::Center, VPos::Top);
    head.draw_text(title, &(FONT, 21, FontStyle::Bold).into_font().color(&BLACK).pos(centre), (w as i32 / 2, 10))?;
    head.draw_text(subtitle, &(FONT, 15).into_font().color(&BLACK).pos(centre), (w as i32 / 2, 40))?;
    Ok(body)
}

/// A number for a label: at most 3 decimals, no trailing zeros (`21`, `0.5`, `68.4`); huge or tiny in
/// exponent form ([`Num`]: `1e300`).
pub fn num(x: f64) -> String {
    let s = format!("{:.3}", Num(x));
    if s.contains('e') {
        return Num(x).to_string();
    }
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Output format, from a file name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Portable Network Graphics.
    Png,
    /// Scalable Vector Graphics.
    Svg,
}

impl Format {
    /// The format a path's extension names.
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            other => bail!(
                "{}: unsupported picture format {:?}; use a .png or .svg file name",
                path.display(),
                other.unwrap_or("")
            ),
        }
    }
}

/// Draw `fig` into `path` (`.png` or `.svg`) at `size` pixels.
pub fn save(fig: &impl Figure, path: &Path, size: (u32, u32)) -> Result<()> {
    let format = Format::of(path)?;
    register_fonts()?;
    let context = || format!("cannot write {}", path.display());
    match format {
        Format::Png => {
            let root = text::TextFix(BitMapBackend::new(path, size)).into_drawing_area();
            fig.draw(&root)?;
            root.present().map_err(|e| anyhow!("{}: {e}", context()))?;
        }
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            fig.draw(&root)?;
            root.present().map_err(|e| anyhow!("{}: {e}", context()))?;
        }
    }
    Ok(())
}
