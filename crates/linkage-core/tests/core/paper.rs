//! Paper Table 1 (SPEC section 8) and Fig. 4, with the default joint model.

use linkage_core::workspace::Summary;
use linkage_core::{Grid, PaperDesign, WorkspaceSettings};

/// `(design, paper W, paper eta, our n_valid at 21 deg)`.
fn table1() -> [(PaperDesign, f64, f64, usize); 3] {
    [
        (PaperDesign::paper_solution_1(), 0.226, 0.659, 2939),
        (PaperDesign::paper_solution_2(), 0.25, 0.691, 3388),
        (PaperDesign::paper_solution_3(), 0.3, 0.784, 3946),
    ]
}

#[test]
fn eta_agrees_with_table1_within_one_percent() {
    for (d, _, eta_paper, _) in table1() {
        let s = d.linkage().unwrap().workspace(&WorkspaceSettings::paper(), Summary, &()).unwrap();
        let eta = s.eta.unwrap();
        assert!((eta - eta_paper).abs() <= 0.01 * eta_paper, "{d:?}: eta {eta} vs paper {eta_paper}");
    }
}

#[test]
fn w_at_21_degrees_is_larger_than_the_papers_and_reported_as_is() {
    // Our cone model (SPEC section 6) at the paper's +-21 deg admits more poses than Table 1 says;
    // these counts are the honest figures the README reports.
    // A grid of round angles can have poses exactly at the limit (design 1 has two, at phi1 = 0,
    // phi2 = +-21 deg): they count as within (`JOINT_LIMIT_TOLERANCE`), on every CPU.
    let settings = WorkspaceSettings::paper();
    for (d, w_paper, _, n_valid) in table1() {
        let l = d.linkage().unwrap();
        let s = l.workspace(&settings, Summary, &()).unwrap();
        let g = settings.grid;
        let at_limit = (0..g.phi1.len)
            .flat_map(|i| (0..g.phi2.len).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                l.analyze(g.pose(i, j)).is_ok_and(|p| (p.max_joint_angle() - settings.joint_limit).abs() < 1e-9)
            })
            .count();
        assert_eq!(at_limit, if n_valid == 2939 { 2 } else { 0 }, "{d:?}: poses at the limit");
        assert_eq!(s.n_total, 10201);
        assert_eq!(s.n_valid, n_valid, "{d:?}");
        assert!(s.w > w_paper + 0.05, "{d:?}");
    }
}

#[test]
fn an_18_25_degree_cone_reproduces_table1_w() {
    // The README's explanation: the paper's W values all correspond to a cone of about 18.2-18.3 deg in
    // this joint model, the same for all three designs; eta hardly depends on the limit.
    let settings = WorkspaceSettings::from_degrees(25.0, 0.5, 18.25).unwrap();
    for (d, w_paper, eta_paper, _) in table1() {
        let s = d.linkage().unwrap().workspace(&settings, Summary, &()).unwrap();
        assert!((s.w - w_paper).abs() < 0.004, "{d:?}: W {} vs {w_paper}", s.w);
        assert!((s.eta.unwrap() - eta_paper).abs() < 0.01 * eta_paper);
    }
}

#[test]
fn figure4_real_region() {
    // Fig. 4 prototype: the real-solution region on [-90, 90] deg is a closed island around neutral.
    let l = PaperDesign::paper_figure_4().linkage().unwrap();
    let grid = Grid::paper_real_region();
    let mut real = vec![false; grid.len()];
    let settings = WorkspaceSettings { grid, joint_limit: 21f64.to_radians() };
    l.workspace(&settings, linkage_core::workspace::RealInto::new(&mut real[..]), &()).unwrap();
    let n = grid.phi2.len;
    assert_eq!(real.len(), 181 * 181);
    assert!(real[90 * n + 90], "neutral is real");
    assert!(!real[0] && !real[n - 1] && !real[180 * n] && !real[181 * 181 - 1], "corners are not");
    let count = real.iter().filter(|&&r| r).count();
    assert!(count > 5000 && count < 25000, "real points {count}");
}
