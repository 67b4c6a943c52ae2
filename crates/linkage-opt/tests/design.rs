//! The linkage design problem: the continuous constraint measure against the per-point maps, exact
//! feasibility of every reported optimum (re-checked through the core's own workspace evaluation),
//! determinism, the paper's start, an impossible constraint, gait coverage (checked sample by sample with
//! `Linkage::analyze`), the Pareto front, and the optimiser against an exhaustive grid.

use linkage_core::workspace::{JointCosInto, Maps, Summary};
use linkage_core::{
    Control, FnControl, FootAngles, JointKind, Linkage, PaperDesign, Progress, Trajectory, WorkspaceSettings,
    PAPER_B_MM,
};
use linkage_opt::multistart::{grid_search, pareto_front, refine};
use linkage_opt::paper::{DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2};
use linkage_opt::{Candidate, MultiStart, OptError, PaperEvaluation, PaperOptimum, Penalty, Problem};

/// The paper's problem without a constraint: default bounds, `B = 68.4 mm`.
fn paper() -> Problem {
    Problem::paper_with([DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2], PAPER_B_MM).unwrap()
}

/// Candidates and optima of the paper's problem read in its terms (`A`, `C`, `L2` at `B = 68.4 mm`).
trait PaperTerms {
    fn paper_evaluate(&self, a: f64, c: f64, l2: f64) -> Result<PaperEvaluation, OptError>;
}

impl PaperTerms for Problem {
    fn paper_evaluate(&self, a: f64, c: f64, l2: f64) -> Result<PaperEvaluation, OptError> {
        let x = vec![a, c, l2];
        Ok(PaperEvaluation::of(&Candidate { evaluation: self.evaluate(&x)?, x }, PAPER_B_MM))
    }
}

fn paper_optimize(ms: &MultiStart, p: &Problem, control: &dyn Control) -> Result<PaperOptimum, OptError> {
    Ok(PaperOptimum::of(&ms.optimize(p, control)?, PAPER_B_MM))
}

/// A front's rows as `(W_min, optimum in the paper's terms)`.
fn paper_rows(front: linkage_opt::ParetoFront) -> Vec<(f64, PaperOptimum)> {
    front.rows.iter().map(|r| (r.w_min, PaperOptimum::of(&r.optimum, PAPER_B_MM))).collect()
}

const ANKLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/gait/ankle_angles_falisse2019_subject1.csv");

/// A coarser grid than the paper's (1 deg instead of 0.5 deg: 51 x 51 points) so that debug-build tests stay
/// fast; the measure's definition does not depend on the grid.
fn coarse() -> WorkspaceSettings {
    WorkspaceSettings::from_degrees(25.0, 1.0, 21.0).unwrap()
}

fn coarse_problem(w_min: f64) -> Problem {
    Problem::paper(w_min).unwrap().with_settings(coarse()).unwrap()
}

fn quick() -> MultiStart {
    MultiStart::new().with_starts(3).unwrap().with_max_evaluations(250).unwrap()
}

fn linkage_of(e: &PaperEvaluation) -> Linkage {
    e.design.linkage().unwrap()
}

/// The independent check: W from the core's plain workspace evaluation.
fn core_w(e: &PaperEvaluation, settings: &WorkspaceSettings) -> f64 {
    linkage_of(e).workspace(settings, Summary, &()).unwrap().w
}

#[test]
fn joint_cos_evaluation_matches_the_maps() {
    let settings = coarse();
    for d in
        [PaperDesign::paper_solution_1(), PaperDesign::paper_solution_3(), PaperDesign::new(45.0, 7.0, 52.0).unwrap()]
    {
        let l = d.linkage().unwrap();
        let report = l.workspace(&settings, Maps, &()).unwrap();
        let mut cos = vec![0.0; settings.grid.len()];
        let s = l.workspace(&settings, JointCosInto::new(&mut cos[..]), &()).unwrap();
        assert_eq!(s, report.summary);
        for (c, a) in cos.iter().zip(&report.maps.max_joint_angle) {
            assert_eq!(c.is_nan(), a.is_nan());
            if !a.is_nan() {
                assert!((c.acos() - a).abs() < 1e-12);
            }
        }
    }
    let l = PaperDesign::paper_solution_1().linkage().unwrap();
    assert!(l.workspace(&settings, JointCosInto::new(&mut [0.0; 3][..]), &()).is_err());
}

#[test]
fn w_violation_is_the_kth_smallest_joint_angle_and_agrees_with_the_count() {
    let settings = coarse();
    let n = settings.grid.len();
    let designs = [(60.0, 0.0, 34.0), (60.0, 3.0, 62.0), (44.0, 0.0, 30.0), (52.0, 12.0, 45.0), (41.0, 19.0, 69.0)];
    for w_min in [0.1, 0.2, 0.25, 0.3, 0.35, 0.5] {
        let problem = coarse_problem(w_min);
        let k = (1..=n).find(|&k| k as f64 / n as f64 >= w_min).unwrap();
        for &(a, c, l2) in &designs {
            let e = problem.paper_evaluate(a, c, l2).unwrap();
            // Independent route: sort the map's angles, unreachable last.
            let maps =
                PaperDesign::new(a, c, l2).unwrap().linkage().unwrap().workspace(&settings, Maps, &()).unwrap().maps;
            let mut angles: Vec<f64> =
                maps.max_joint_angle.iter().map(|v| if v.is_nan() { f64::INFINITY } else { *v }).collect();
            angles.sort_by(f64::total_cmp);
            let v = e.w_violation.unwrap();
            if angles[k - 1].is_finite() {
                assert!(
                    (v - (angles[k - 1] - linkage_core::joint_limit_bound(settings.joint_limit))).abs() < 1e-12,
                    "{a} {c} {l2} {w_min}"
                );
            } else {
                assert!(v > std::f64::consts::PI - settings.joint_limit);
            }
            assert_eq!(v <= 0.0, e.w >= w_min, "{a} {c} {l2} {w_min}: v {v}, w {}", e.w);
            assert_eq!(e.feasible, e.w >= w_min);
        }
    }
}

#[test]
fn w_violation_moves_continuously_with_the_design() {
    // W is a staircase in L2, the measure is not: small steps give small changes.
    let problem = coarse_problem(0.3);
    let mut prev: Option<f64> = None;
    let mut distinct = 0;
    for i in 0..=40 {
        let l2 = 40.0 + 0.05 * i as f64;
        let v = problem.paper_evaluate(55.0, 2.0, l2).unwrap().w_violation.unwrap();
        if let Some(p) = prev {
            assert!((v - p).abs() < 2e-3, "jump at L2 = {l2}: {p} -> {v}");
            distinct += (v != p) as usize;
        }
        prev = Some(v);
    }
    assert!(distinct > 30, "the measure should change at almost every step ({distinct})");
}

#[test]
fn reported_optimum_is_always_feasible() {
    let settings = coarse();
    let penalties = [MultiStart::DEFAULT_PENALTY, Penalty::FeasibilityFirst, Penalty::Exact { weight: 0.1 }];
    for (w_min, penalty) in [0.15, 0.25, 0.3, 0.4].into_iter().flat_map(|w| penalties.map(|p| (w, p))) {
        // A weight far below the constraint's multiplier puts the penalised minimum outside the feasible set:
        // the reported design must still be feasible (the best feasible one evaluated).
        let r = paper_optimize(&quick().with_penalty(penalty).unwrap(), &coarse_problem(w_min), &()).unwrap();
        let Some(best) = r.best else {
            // Allowed only for the weak penalty, and then said plainly.
            assert_eq!(penalty, Penalty::Exact { weight: 0.1 }, "W_min {w_min}: {:?}", r.closest);
            assert!(!r.closest.unwrap().feasible);
            continue;
        };
        assert!(best.feasible && best.w >= w_min);
        assert!(core_w(&best, &settings) >= w_min, "W_min {w_min}: {best:?}");
        assert!(r.closest.is_none());
        let [ba, bc, bl] = [DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2];
        assert!(ba.0 <= best.design.a && best.design.a <= ba.1);
        assert!(bc.0 <= best.design.c && best.design.c <= bc.1);
        assert!(bl.0 <= best.design.l2 && best.design.l2 <= bl.1);
    }
}

#[test]
fn same_seed_same_result_bit_for_bit_in_parallel_and_sequentially() {
    let problem = coarse_problem(0.3);
    let a = paper_optimize(&quick().with_seed(7), &problem, &()).unwrap();
    let b = paper_optimize(&quick().with_seed(7), &problem, &()).unwrap();
    let c = paper_optimize(&quick().with_seed(7).with_parallel(false), &problem, &()).unwrap();
    assert_eq!(a, b);
    assert_eq!(a, c);
    let d = paper_optimize(&quick().with_seed(8), &problem, &()).unwrap();
    assert_ne!(a.starts[1].start, d.starts[1].start, "the seed must change the starts");
    assert_eq!(a.starts[0].start, [60.0, 0.0, 34.0], "the paper's solution 1 is always the first start");
}

#[test]
fn optimiser_matches_or_beats_the_paper_solution_1_start() {
    let settings = coarse();
    let sol1 = PaperDesign::paper_solution_1().linkage().unwrap().workspace(&settings, Summary, &()).unwrap();
    // At W_min = solution 1's own W it is feasible, so the optimum can only be as good or better.
    for w_min in [sol1.w, sol1.w - 0.05] {
        let r = paper_optimize(&quick(), &coarse_problem(w_min), &()).unwrap();
        let best = r.best.unwrap();
        assert!(best.eta.unwrap() <= sol1.eta.unwrap(), "{w_min}: {best:?} vs {sol1:?}");
    }
}

#[test]
fn impossible_w_min_reports_no_design() {
    let r = paper_optimize(&quick(), &coarse_problem(0.99), &()).unwrap();
    assert!(r.best.is_none() && !r.feasible());
    let closest = r.closest.expect("the least-violating design is reported for diagnosis");
    assert!(!closest.feasible && closest.w < 0.99 && closest.violation > 0.0);
}

#[test]
fn gait_coverage_gives_a_design_where_every_sample_is_valid() {
    let traj = Trajectory::from_path_for(ANKLE, JointKind::Ankle).unwrap();
    assert_eq!(traj.phi.len(), 100);
    let settings = coarse();
    for w_min in [None, Some(0.25)] {
        let problem =
            paper().with_settings(settings).unwrap().with_w_min(w_min).unwrap().with_cover(traj.phi.clone()).unwrap();
        let r = paper_optimize(&quick(), &problem, &()).unwrap();
        let best = r.best.unwrap_or_else(|| panic!("{w_min:?}: {:?}", r.closest));
        assert_eq!(best.cover_valid, Some(100));
        assert!(best.cover_violation.unwrap() <= 0.0);
        let l = linkage_of(&best);
        for (i, &phi) in traj.phi.iter().enumerate() {
            let pose = l.analyze(phi).unwrap_or_else(|e| panic!("sample {i} unreachable: {e}"));
            assert!(
                pose.max_joint_angle() <= linkage_core::joint_limit_bound(settings.joint_limit),
                "sample {i}: {}",
                pose.max_joint_angle().to_degrees()
            );
        }
        if let Some(w) = w_min {
            assert!(core_w(&best, &settings) >= w);
        }
    }
}

/// The gait measure is the worst sample's: a reachable sample's joint excess, recomputed here from the
/// linkage's joint angles and limit; for one out of reach `pi` plus `sqrt(-D) / l^2` of its worse chain, with
/// `D = e1^2 + e2^2 - e3^2` from the IK coefficients (and the IK's own error agreeing on `D`); 0 when every
/// sample is valid. The count of invalid samples is not part of it.
#[test]
fn cover_measure_is_the_worst_samples_excess_or_pi_plus_its_reach_depth() {
    let (a, c, l2) = (50.0, 5.0, 40.0);
    let l = PaperDesign::new(a, c, l2).unwrap().linkage().unwrap();
    let limit = WorkspaceSettings::paper().joint_limit;
    let with = |phi: &[FootAngles]| paper().with_cover(phi.to_vec()).unwrap().paper_evaluate(a, c, l2).unwrap();
    let far_phi = FootAngles::from_degrees(85.0, 85.0);
    let depth = |phi: FootAngles| {
        let e = l.ik_coefficients(phi);
        (0..2)
            .map(|k| {
                let d = e[k][0] * e[k][0] + e[k][1] * e[k][1] - e[k][2] * e[k][2];
                let rod = l.chains()[k].spec().crank().unwrap().l;
                (-d).max(0.0).sqrt() / (rod * rod)
            })
            .fold(0.0, f64::max)
    };
    match l.ik(far_phi) {
        Err(linkage_core::LinkageError::Unreachable { chain, discriminant, .. }) => {
            let k = linkage_core::ChainId::BOTH.iter().position(|&c| c == chain).unwrap();
            let e = l.ik_coefficients(far_phi)[k];
            let d = e[0] * e[0] + e[1] * e[1] - e[2] * e[2];
            assert!(discriminant < 0.0 && (discriminant - d).abs() <= 1e-9 * d.abs(), "{discriminant} vs {d}");
        }
        other => panic!("{other:?}"),
    }
    let far = with(&[far_phi]);
    let want = std::f64::consts::PI + depth(far_phi);
    assert!(depth(far_phi) > 0.01);
    assert!(!far.feasible && far.cover_valid == Some(0), "{far:?}");
    assert!((far.cover_violation.unwrap() - want).abs() <= 1e-12, "{far:?} vs {want}");
    let beyond = (1..80)
        .map(|d| FootAngles::from_degrees(0.5 * d as f64, 0.5 * d as f64))
        .find(|&phi| l.ik(phi).is_ok_and(|alpha| !l.joints_within(&l.joint_angles(phi, alpha), limit)))
        .expect("a reachable pose beyond the limit");
    let angles = l.joint_angles(beyond, l.ik(beyond).unwrap());
    let excess = angles.iter().map(|&x| x - linkage_core::joint_limit_bound(limit)).fold(f64::NEG_INFINITY, f64::max);
    let e = with(&[beyond]);
    assert!(!e.feasible && excess > 0.0);
    assert!((e.cover_violation.unwrap() - excess).abs() <= 1e-12, "{e:?} vs {excess}");
    assert_eq!(e.violation, e.cover_violation.unwrap());
    // The worst sample decides, however many others are invalid or valid.
    let both = with(&[FootAngles::ZERO, beyond, beyond, far_phi, beyond]);
    assert_eq!((both.cover_valid, both.cover_violation), (Some(1), far.cover_violation));
    let some = with(&[FootAngles::ZERO, beyond, beyond]);
    assert_eq!((some.cover_valid, some.cover_violation), (Some(1), e.cover_violation));
    let near = with(&[FootAngles::ZERO]);
    assert!(near.feasible && near.cover_violation == Some(0.0) && near.violation == 0.0);
}

/// Across the edge of gait coverage (at the cover optimum's `A = 60`, `L2 = 70` mm, where lowering `C` takes
/// ankle samples past their joint limit) the gait term starts from 0 and grows in proportion to the step, so
/// the exact penalty's score is continuous there: no step of a sample count (`weight / n = 0.1` here).
#[test]
fn cover_measure_is_continuous_across_the_coverage_edge() {
    let traj = Trajectory::from_path_for(ANKLE, JointKind::Ankle).unwrap();
    let problem = paper().with_settings(coarse()).unwrap().with_cover(traj.phi).unwrap();
    let at = |c: f64| problem.evaluate(&[60.0, c, 70.0]).unwrap();
    // `out` infeasible, `inside` feasible, bisected onto the edge.
    let (mut out, mut inside) = (15.0, 20.0);
    assert!(!at(out).feasible && at(inside).feasible);
    for _ in 0..60 {
        let mid = 0.5 * (out + inside);
        if at(mid).feasible {
            inside = mid;
        } else {
            out = mid;
        }
    }
    assert!((inside - out) < 1e-12 && (18.7..18.9).contains(&inside), "edge at C = {inside}");
    let exact = Penalty::Exact { weight: 10.0 };
    let mut slopes = Vec::new();
    for h in [1e-2, 1e-3, 1e-4, 1e-5] {
        let (feasible, infeasible) = (at(inside + h), at(out - h));
        assert!(feasible.feasible && feasible.gait_violation == Some(0.0));
        let v = infeasible.gait_violation.unwrap();
        assert!(!infeasible.feasible && v > 0.0 && infeasible.gait_valid < Some(100), "{infeasible:?}");
        slopes.push(v / h);
        let step = infeasible.score(exact) - feasible.score(exact);
        assert!(step.abs() < h, "score step {step} over 2h = {}", 2.0 * h);
    }
    // A slope that settles (the excess is smooth in C), not one that blows up as a step's would.
    let (first, last) = (slopes[0], slopes[slopes.len() - 1]);
    assert!(last > 0.0 && (last / first - 1.0).abs() < 0.5, "{slopes:?}");
}

#[test]
fn pareto_eta_is_non_decreasing_and_every_row_feasible() {
    let settings = coarse();
    let problem = paper().with_settings(settings).unwrap();
    let w_mins = [0.30, 0.20, 0.25, 0.35];
    let rows = paper_rows(pareto_front(&problem, &w_mins, &quick(), &()).unwrap());
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), vec![0.20, 0.25, 0.30, 0.35]);
    let mut prev = 0.0;
    for (w_min, optimum) in &rows {
        let best = optimum.best.unwrap();
        assert!(core_w(&best, &settings) >= *w_min);
        let eta = best.eta.unwrap();
        assert!(eta >= prev, "eta fell from {prev} to {eta} at W_min {w_min}");
        prev = eta;
    }
    // The trade-off the paper describes: more workspace costs transmission.
    assert!(rows[3].1.best.unwrap().eta.unwrap() > rows[0].1.best.unwrap().eta.unwrap());
}

/// The front's rows do not depend on the number of threads (rows, and the starts of each row, run in
/// parallel); nor on the order the values are given in.
#[test]
fn pareto_rows_are_the_same_on_one_and_two_threads() {
    let problem = paper().with_settings(coarse()).unwrap();
    let w_mins = [0.22, 0.26, 0.30, 0.34];
    let on = |threads: usize, w: &[f64]| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| pareto_front(&problem, w, &quick(), &()).unwrap())
    };
    let one = on(1, &w_mins);
    assert_eq!(one, on(2, &w_mins));
    assert_eq!(one, on(2, &[0.34, 0.22, 0.30, 0.26]));
    let sequential = pareto_front(&problem, &w_mins, &quick().with_parallel(false), &());
    assert_eq!(one, sequential.unwrap());
}

/// An interrupt stops a run within a few evaluations and reports the best feasible design seen so far,
/// flagged; an interrupted front keeps only the rows that had finished.
#[test]
fn interrupt_stops_early_with_the_best_so_far() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let problem = coarse_problem(0.25);
    let full = paper_optimize(&quick().with_parallel(false), &problem, &()).unwrap();
    assert!(!full.interrupted);
    // Stop after 60 evaluations (the hook is asked once before each).
    let asked = AtomicUsize::new(0);
    let stop = FnControl::stop_when(|| asked.fetch_add(1, Ordering::SeqCst) >= 60);
    let cut = paper_optimize(&quick().with_parallel(false), &problem, &stop).unwrap();
    assert!(cut.interrupted);
    assert!(cut.evaluations <= 60 && cut.evaluations < full.evaluations / 4, "{}", cut.evaluations);
    let best = cut.best.expect("the paper's start is feasible at W_min 0.25");
    assert!(best.feasible && best.eta.unwrap() >= full.best.unwrap().eta.unwrap());
    assert_eq!(cut.starts[0].stop, linkage_opt::StopReason::Interrupted);

    let problem = paper().with_settings(coarse()).unwrap();
    let w_mins = [0.22, 0.26, 0.30];
    let opts = quick().with_parallel(false);
    // Interrupted once the first row's optimisation has reported.
    let first_done = std::sync::atomic::AtomicBool::new(false);
    let control = FnControl::new(
        || first_done.load(Ordering::SeqCst),
        |p: Progress| first_done.store(p.done >= 1, Ordering::SeqCst),
    );
    let front = pareto_front(&problem, &w_mins, &opts, &control).unwrap();
    assert!(front.interrupted);
    assert_eq!(front.rows.len(), 1, "only the first row had finished");
    assert_eq!(front.rows[0].w_min, 0.22);
    assert!(front.rows[0].optimum.best.is_some() && !front.rows[0].optimum.interrupted);
    let never = pareto_front(&problem, &w_mins, &opts, &()).unwrap();
    assert!(!never.interrupted && never.rows.len() == 3);
}

/// A stop asked before a run begins costs no evaluation (a sweep's later rows after Ctrl-C: issue 31 item
/// 25), and a sweep stopped so returns no row, flagged.
#[test]
fn a_stop_before_the_start_costs_no_evaluation() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let problem = coarse_problem(0.25);
    let o = paper_optimize(&quick(), &problem, &AtomicBool::new(true)).unwrap();
    assert!(o.interrupted && o.evaluations == 0 && o.best.is_none() && o.starts.is_empty());
    // Stopped once the first row is under way: every later row returns at once.
    let asked = AtomicUsize::new(0);
    let stop = FnControl::stop_when(|| asked.fetch_add(1, Ordering::SeqCst) >= 5);
    let problem = paper().with_settings(coarse()).unwrap();
    let w_mins: Vec<f64> = (0..40).map(|k| 0.2 + 0.005 * k as f64).collect();
    let front = pareto_front(&problem, &w_mins, &quick().with_parallel(false), &stop).unwrap();
    assert!(front.interrupted && front.rows.is_empty());
    // The first row's five evaluations and a few questions each of the rest, not a start of theirs.
    assert!(asked.load(Ordering::SeqCst) < 5 + 3 * w_mins.len(), "{}", asked.load(Ordering::SeqCst));
}

#[test]
fn optimiser_is_within_half_a_percent_of_a_grid_search_with_refinement() {
    // Coarse exhaustive grid (A step 2, C step 2, L2 step 4 mm), then a local refinement of its best;
    // the fine grid of the README figures is in `examples/grid_reference.rs`.
    let settings = coarse();
    for w_min in [0.25, 0.30] {
        let problem = coarse_problem(w_min);
        let g = grid_search(&problem, &[2.0, 2.0, 4.0]).unwrap().unwrap();
        let reference = refine(&problem, &g.x, 0.02).unwrap().unwrap();
        let reference = reference.evaluation.eta.unwrap().min(g.evaluation.eta.unwrap());
        let best = paper_optimize(&MultiStart::new(), &problem, &()).unwrap().best.unwrap();
        assert!(core_w(&best, &settings) >= w_min);
        let eta = best.eta.unwrap();
        assert!(eta <= reference * 1.005, "W_min {w_min}: optimiser {eta} vs grid {reference}");
    }
}

/// The paper's problem itself (its 0.5 deg grid): the optimiser within 0.5 % of a coarse exhaustive grid
/// (A, C step 2 mm, L2 step 4 mm) refined locally, and its optima unchanged (0.594960 at W_min 0.25,
/// 0.651818 at 0.30; `examples/grid_reference.rs` has the fine grid: 0.595055 and 0.652350 raw, 0.594963 and
/// 0.651544 refined).
#[test]
fn paper_problem_optimum_is_within_half_a_percent_of_a_refined_grid() {
    for (w_min, expected) in [(0.25, 0.594960), (0.30, 0.651818)] {
        let problem = Problem::paper(w_min).unwrap();
        let g = grid_search(&problem, &[2.0, 2.0, 4.0]).unwrap().unwrap();
        let refined = refine(&problem, &g.x, 0.02).unwrap().unwrap();
        let reference = refined.evaluation.eta.unwrap().min(g.evaluation.eta.unwrap());
        let best = paper_optimize(&MultiStart::new(), &problem, &()).unwrap().best.unwrap();
        let eta = best.eta.unwrap();
        assert!(eta <= reference * 1.005, "W_min {w_min}: optimiser {eta} vs refined grid {reference}");
        assert!((eta - expected).abs() < 5e-7, "W_min {w_min}: optimiser {eta}, was {expected}");
    }
}

/// `linkage pareto`'s default sweep (4 starts a row, no polish: the warm start from the row below refines
/// each row) stays within 0.1 % of `optimize`'s 8-start optima at the two `W_min` the paper reports (as
/// pinned by `paper_problem_optimum_is_within_half_a_percent_of_a_refined_grid`), and its rows spend only
/// their starts' evaluations (a polish run would add its own).
#[test]
fn the_default_sweep_stays_within_a_tenth_of_a_percent_of_the_optima() {
    let problem = Problem::paper(0.25).unwrap();
    let w_mins: Vec<f64> = (0..=20).map(|i| 0.20 + 0.01 * i as f64).collect();
    let sweep = MultiStart::new().with_starts(MultiStart::SWEEP_STARTS).unwrap();
    let rows = paper_rows(pareto_front(&problem, &w_mins, &sweep, &()).unwrap());
    for (w_min, optimum) in &rows {
        let spent: usize = optimum.starts.iter().map(|s| s.evaluations).sum();
        assert_eq!(optimum.evaluations, spent, "W_min {w_min}");
        assert_eq!(optimum.starts.len(), MultiStart::SWEEP_STARTS + usize::from(*w_min > 0.2), "W_min {w_min}");
    }
    for (w_min, optimum) in [(0.25, 0.594960), (0.30, 0.651818)] {
        let row = rows.iter().find(|r| (r.0 - w_min).abs() < 1e-9).unwrap();
        let eta = row.1.best.unwrap().eta.unwrap();
        assert!((eta - optimum).abs() < 1e-3 * optimum, "W_min {w_min}: sweep {eta}, optimize {optimum}");
    }
}

#[test]
fn bad_configuration_is_a_typed_error() {
    let d = paper();
    let (a, c, l2) = ((40.0, 60.0), (0.0, 20.0), (30.0, 70.0));
    for (bounds, bad) in [
        ([(60.0, 40.0), c, l2], "a"),
        ([a, (-1.0, 20.0), l2], "c"),
        ([a, c, (f64::NAN, 70.0)], "l2"),
        // Sizes no design may have (PaperDesign refuses them), refused up front rather than mid-run.
        ([(40.0, 2e6), c, l2], "a"),
        ([a, c, (1e-9, 70.0)], "l2"),
        ([(40.0, 6e5), (0.0, 6e5), l2], "c"),
    ] {
        let result = Problem::paper_with(bounds, PAPER_B_MM);
        assert!(
            matches!(result, Err(OptError::InvalidDesignBound { variable, .. }) if variable == bad),
            "{bounds:?}: {result:?}"
        );
    }
    assert!(matches!(Problem::paper_with([a, c, l2], 2e6), Err(OptError::InvalidOption { name: "b", .. })));
    assert!(matches!(d.clone().with_w_min(Some(1.5)), Err(OptError::InvalidOption { name: "w_min", .. })));
    assert!(matches!(Problem::paper_with([a, c, l2], -1.0), Err(OptError::InvalidOption { name: "b", .. })));
    assert!(matches!(
        d.clone().with_cover(vec![FootAngles::new(f64::NAN, 0.0)]),
        Err(OptError::InvalidOption { name: "cover", .. })
    ));
    assert!(MultiStart::new().with_starts(0).is_err());
    assert!(MultiStart::new().with_penalty(Penalty::Exact { weight: -1.0 }).is_err());
}

/// `Linkage::joint_excess`'s sign is `joints_within`'s test (margin 0), and with a margin the test against
/// each joint's own limit less it, on the humanoid example (every joint its own limit) over random poses.
#[test]
fn joint_excess_is_the_joint_limit_test() {
    use rand::{Rng, SeedableRng};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l =
        linkage_core::DesignFile::from_path(&root.join("designs/humanoid-optimize.toml")).unwrap().linkage().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let (mut within, mut beyond) = (0, 0);
    for _ in 0..2000 {
        let phi = FootAngles::new(rng.random_range(-0.7..0.5), rng.random_range(-0.4..0.4));
        let Ok(alpha) = l.ik(phi) else { continue };
        let angles = l.joint_angles(phi, alpha);
        let default = 30f64.to_radians();
        let e = l.joint_excess(&angles, default, 0.0);
        assert_eq!(e <= 0.0, l.joints_within(&angles, default), "{phi:?}");
        within += (e <= 0.0) as usize;
        beyond += (e > 0.0) as usize;
        let m = 2f64.to_radians();
        let limits = l.joint_limits(default);
        let by_hand = (0..4).all(|k| angles[k] <= limits[k] - m + linkage_core::JOINT_LIMIT_TOLERANCE);
        assert_eq!(l.joint_excess(&angles, default, m) <= 0.0, by_hand);
    }
    assert!(within > 100 && beyond > 100, "{within} within, {beyond} beyond");
}
