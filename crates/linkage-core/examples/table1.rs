//! Paper Table 1 with this crate's model: `cargo run --release -p linkage-core --example table1`.
use linkage_core::{PaperDesign, WorkspaceSettings};

fn main() -> Result<(), linkage_core::LinkageError> {
    for (name, d) in [
        ("1", PaperDesign::paper_solution_1()),
        ("2", PaperDesign::paper_solution_2()),
        ("3", PaperDesign::paper_solution_3()),
        ("fig4", PaperDesign::paper_figure_4()),
    ] {
        let l = d.linkage()?;
        for lim in [21.0, 18.25] {
            let s =
                l.workspace(&WorkspaceSettings::from_degrees(25.0, 0.5, lim)?, linkage_core::workspace::Summary, &())?;
            println!(
                "{name:5} limit {lim:5}: W {:.4} eta {:.4} real {} valid {}",
                s.w,
                s.eta.unwrap_or(f64::NAN),
                s.n_real,
                s.n_valid
            );
        }
    }
    Ok(())
}
