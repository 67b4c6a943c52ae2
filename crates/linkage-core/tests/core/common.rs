//! Seeded designs and poses shared by the tests.

use linkage_core::nalgebra::Vector3;
use linkage_core::workspace::Summary;
use linkage_core::{
    Chain, ChainKind, ChainOptions, CrankSpec, FootAngles, JointSpec, LinearSpec, Linkage, LinkageSpec, PaperDesign,
    Travel,
};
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

/// A unit vector near `v` (each component moved by up to `spread`).
fn near(r: &mut ChaCha8Rng, v: [f64; 3], spread: f64) -> Vector3<f64> {
    let u = Vector3::from(v) + Vector3::from_fn(|_, _| r.random_range(-spread..spread));
    u / u.norm()
}

/// Seeded linkages on general joints: axes off `y` and `z` and not at right angles, an offset, tilted servo
/// axes, rods of different lengths (some not matching the points, so that the neutral servo angle is not
/// zero), firmware conventions, tilted housings and per-joint travel. Each assembles and has valid poses
/// within `+-20 deg` at 30-degree joints.
pub fn general_joint_linkages(n: usize, seed: u64) -> Vec<Linkage> {
    general_joint_linkages_with(n, seed, 0.0)
}

/// [`general_joint_linkages`] with each chain a linear actuator with probability `linear_share` (its base
/// joint where the crank tip would be, a stroke about its neutral length, some narrow enough to be passed on
/// the grid); with `linear_share > 0` only linkages with at least one linear chain are kept.
pub fn general_joint_linkages_with(n: usize, seed: u64, linear_share: f64) -> Vec<Linkage> {
    let mut r = rng(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let joint = JointSpec {
            axis1: near(&mut r, [0.0, 1.0, 0.0], 0.3),
            axis2: near(&mut r, [0.0, 0.0, 1.0], 0.3),
            offset: Vector3::from_fn(|_, _| r.random_range(-15.0..15.0)),
            axis1_point: Vector3::zeros(),
        };
        // A frame whose origin is off the first axis: every point moved by the same vector.
        let shift = Vector3::from_fn(|_, _| r.random_range(-30.0..30.0));
        let joint = JointSpec { offset: joint.offset + shift, axis1_point: shift, ..joint };
        let mut chains = Vec::new();
        let mut options = [ChainOptions::default(); 2];
        for (k, side) in [1.0, -1.0].into_iter().enumerate() {
            let s =
                Vector3::new(r.random_range(40.0..60.0), r.random_range(-10.0..0.0), side * r.random_range(25.0..40.0));
            let n = near(&mut r, [0.0, 0.0, 1.0], 0.2);
            let crank = Vector3::new(r.random_range(-3.0..3.0), r.random_range(35.0..50.0), r.random_range(-3.0..3.0));
            let p =
                Vector3::new(r.random_range(-5.0..5.0), r.random_range(25.0..40.0), side * r.random_range(25.0..40.0));
            let l = (s + crank - p).norm() * if r.random_bool(0.5) { 1.0 } else { r.random_range(0.97..1.03) };
            let linear = linear_share > 0.0 && r.random_bool(linear_share);
            if linear {
                let base = s + crank;
                let length = (base - p).norm();
                let width = if r.random_bool(0.5) { r.random_range(0.03..0.08) } else { 0.3 };
                let stroke = [length * (1.0 - width * r.random_range(0.5..1.5)), length * (1.0 + width)];
                chains.push(LinearSpec { base: base + shift, p: p + shift, stroke }.into());
            } else {
                chains.push(CrankSpec { s: s + shift, n, r: crank, p: p + shift, l }.into());
            }
            let travel = |r: &mut ChaCha8Rng| match r.random_range(0..3) {
                0 => None,
                1 => Some(Travel::Free),
                _ => Some(Travel::Limit(r.random_range(25f64..40.0).to_radians())),
            };
            options[k] = ChainOptions {
                servo_zero: r.random_range(-1.0..1.0) * if linear { 10.0 } else { 1.0 },
                servo_sign: if r.random_bool(0.5) { 1.0 } else { -1.0 },
                crank_housing: r.random_bool(0.5).then(|| near(&mut r, [1.0, 0.0, 0.0], 0.15)),
                foot_housing: r.random_bool(0.5).then(|| near(&mut r, [1.0, 0.0, 0.0], 0.15)),
                crank_travel: travel(&mut r),
                foot_travel: travel(&mut r),
                servo_range: None,
            };
        }
        let spec = LinkageSpec {
            joint,
            chains: [chains[0], chains[1]],
            options,
            names: ["q1".into(), "q2".into()],
            servo_names: ["s1".into(), "s2".into()],
            anatomy: None,
        };
        let Ok(mut l) = Linkage::from_spec(spec) else { continue };
        if linear_share > 0.0 && l.chains().iter().all(|c| c.kind() == ChainKind::Crank) {
            continue;
        }
        // Servo travel on one chain in two: about the neutral angle, lopsided, 50-120 degrees in all.
        let mut spec = l.spec().clone();
        for k in 0..2 {
            if r.random_bool(0.5) && l.chains()[k].kind() == ChainKind::Crank {
                let o = &mut spec.options[k];
                let neutral = o.servo_sign * [l.neutral_servo_angles().alpha1, l.neutral_servo_angles().alpha2][k];
                let centre = neutral + o.servo_zero + r.random_range(-10f64..10.0).to_radians();
                let half = r.random_range(25f64..60.0).to_radians();
                o.servo_range = Some([centre - half, centre + half]);
            }
        }
        l = Linkage::from_spec(spec).unwrap();
        let settings = linkage_core::WorkspaceSettings::from_degrees(20.0, 2.0, 30.0).unwrap();
        if l.workspace(&settings, Summary, &()).unwrap().w > 0.2 {
            out.push(l);
        }
    }
    out
}

/// All test linkages: paper-like, general chains, general joints, and linear and mixed linkages on general
/// joints.
pub fn linkages() -> Vec<Linkage> {
    let mut v: Vec<Linkage> = paper_like_designs(6).iter().map(|d| d.linkage().unwrap()).collect();
    v.push(general_linkage());
    v.extend(general_joint_linkages(4, 99));
    v.extend(linear_linkages());
    v
}

/// Seeded linkages with one or two linear chains (both kinds: some mixed, some all linear).
pub fn linear_linkages() -> Vec<Linkage> {
    let v = general_joint_linkages_with(6, 5, 0.6);
    let kinds = |l: &Linkage| l.chains().iter().filter(|c| c.kind() == ChainKind::Linear).count();
    assert!(v.iter().any(|l| kinds(l) == 1) && v.iter().any(|l| kinds(l) == 2), "both mixed and all-linear");
    v
}

/// Seeded poses within `+-range_deg`.
pub fn poses(seed: u64, n: usize, range_deg: f64) -> Vec<FootAngles> {
    let mut r = rng(seed);
    (0..n)
        .map(|_| FootAngles::from_degrees(r.random_range(-range_deg..range_deg), r.random_range(-range_deg..range_deg)))
        .collect()
}
