//! Evaluate the paper grid a given number of times (for instruction counting with callgrind).
use linkage_core::{PaperDesign, WorkspaceSettings};
fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let l = PaperDesign::paper_solution_2().linkage().unwrap();
    let s = WorkspaceSettings::paper();
    let mut acc = 0.0;
    for _ in 0..n {
        acc += l.workspace(&s, linkage_core::workspace::Summary, &()).unwrap().w;
    }
    println!("{acc}");
}
