//! Seeded designs and poses shared by the tests.

use linkage_core::nalgebra::Vector3;
use linkage_core::{Chain, FootAngles, Linkage, PaperDesign};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The paper's designs plus seeded random ones within the optimiser's bounds.
pub fn paper_like_designs(n_random: usize) -> Vec<PaperDesign> {
    let mut out = vec![
        PaperDesign::paper_solution_1(),
        PaperDesign::paper_solution_2(),
        PaperDesign::paper_solution_3(),
        PaperDesign::paper_figure_4(),
    ];
    let mut r = rng(7);
    for _ in 0..n_random {
        out.push(
            PaperDesign::with_b(
                r.random_range(40.0..60.0),
                r.random_range(50.0..80.0),
                r.random_range(0.0..20.0),
                r.random_range(30.0..70.0),
            )
            .unwrap(),
        );
    }
    out
}

/// A general, asymmetric linkage: tilted servo axes, cranks with a part along the axis, different rods.
/// The rod lengths are chosen so that the neutral pose assembles at `alpha = 0`.
pub fn general_linkage() -> Linkage {
    let chain = |s: [f64; 3], n: [f64; 3], r: [f64; 3], p: [f64; 3]| {
        let (s, n, r, p) = (Vector3::from(s), Vector3::from(n), Vector3::from(r), Vector3::from(p));
        let l = (s + r - p).norm();
        Chain::new(s, n, r, p, l).unwrap()
    };
    Linkage::new(
        chain([45.0, -5.0, 30.0], [0.1, 0.05, 1.0], [2.0, 38.0, 3.0], [-4.0, 30.0, 33.0]),
        chain([50.0, -8.0, -26.0], [-0.05, 0.1, 1.0], [-1.0, 42.0, -2.0], [3.0, 28.0, -29.0]),
    )
    .unwrap()
}

/// All test linkages: paper-like and general.
pub fn linkages() -> Vec<Linkage> {
    let mut v: Vec<Linkage> = paper_like_designs(6).iter().map(|d| d.linkage().unwrap()).collect();
    v.push(general_linkage());
    v
}

/// Seeded poses within `+-range_deg`.
pub fn poses(seed: u64, n: usize, range_deg: f64) -> Vec<FootAngles> {
    let mut r = rng(seed);
    (0..n)
        .map(|_| FootAngles::from_degrees(r.random_range(-range_deg..range_deg), r.random_range(-range_deg..range_deg)))
        .collect()
}
