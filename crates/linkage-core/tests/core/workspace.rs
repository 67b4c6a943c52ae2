//! Grid evaluation: parallel equals sequential, maps agree with the pose-by-pose API, summary with maps.

use crate::common::linkages;
use linkage_core::workspace::{Maps, RealInto, Summary};
use linkage_core::{workspaces, Grid, LinkageError, PaperDesign, WorkspaceSettings};
use linkage_core::{FnControl, Progress};

#[test]
fn parallel_and_sequential_are_identical() {
    let designs = linkages();
    for settings in [WorkspaceSettings::paper(), WorkspaceSettings::from_degrees(40.0, 1.0, 25.0).unwrap()] {
        let seq: Vec<_> = designs.iter().map(|l| l.workspace(&settings, Summary, &()).unwrap()).collect();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let par = pool.install(|| workspaces(&designs, &[settings], &())).unwrap();
            assert_eq!(seq, par, "{threads} threads");
            let eta_bits =
                |s: &[linkage_core::WorkspaceSummary]| s.iter().map(|s| s.eta.map(f64::to_bits)).collect::<Vec<_>>();
            assert_eq!(eta_bits(&seq), eta_bits(&par));
        }
        for (l, seq) in designs.iter().zip(&seq) {
            assert_eq!(l.workspace(&settings, Maps, &()).unwrap().summary, *seq);
        }
    }
    // Bad settings are refused before any design runs, and no designs is no results.
    let bad = WorkspaceSettings { joint_limit: f64::NAN, ..WorkspaceSettings::paper() };
    assert!(workspaces(&designs, &[bad], &()).is_err());
    assert!(workspaces(&[], &[WorkspaceSettings::paper()], &()).unwrap().is_empty());
}

/// Designs on different grids in one call are each evaluated on their own settings; settings that are neither
/// one for all nor one per design are refused, naming their length.
#[test]
fn each_design_takes_its_own_settings() {
    let designs = linkages();
    let own: Vec<_> = (0..designs.len())
        .map(|i| WorkspaceSettings::from_degrees(20.0 + 5.0 * i as f64, 0.5 + 0.5 * (i % 2) as f64, 21.0).unwrap())
        .collect();
    let each = workspaces(&designs, &own, &()).unwrap();
    for ((l, s), got) in designs.iter().zip(&own).zip(&each) {
        assert_eq!(*got, l.workspace(s, Summary, &()).unwrap());
        assert_eq!(got.n_total, s.grid.len());
    }
    assert!(each.windows(2).all(|w| w[0].n_total != w[1].n_total));
    let err = workspaces(&designs, &own[..2], &()).unwrap_err();
    assert!(err.to_string().contains("settings length") && err.to_string().contains('2'), "{err}");
}

/// A control hears of every row in order (half of them for a mirror-symmetric design, which solves half), and
/// of every design of a batch; asked to stop partway through, the grid ends with `Interrupted`.
#[test]
fn control_hears_progress_and_stops() {
    use std::sync::Mutex;
    let l = PaperDesign::paper_solution_2().linkage().unwrap();
    let seen = Mutex::new(Vec::new());
    let control = FnControl::new(|| false, |p: Progress| seen.lock().unwrap().push((p.done, p.total)));
    l.workspace(&WorkspaceSettings::paper(), Summary, &control).unwrap();
    let want: Vec<_> = (1..=51).map(|i| (i, 51)).collect();
    assert_eq!(*seen.lock().unwrap(), want);
    let rows = std::sync::atomic::AtomicUsize::new(0);
    let stop_at_10 = FnControl::new(
        || rows.load(std::sync::atomic::Ordering::Relaxed) >= 10,
        |_| {
            rows.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        },
    );
    assert_eq!(l.workspace(&WorkspaceSettings::paper(), Maps, &stop_at_10), Err(LinkageError::Interrupted));
    assert_eq!(rows.into_inner(), 10);
    let designs = linkages();
    let done = Mutex::new(Vec::new());
    let batch = FnControl::new(|| false, |p: Progress| done.lock().unwrap().push(p.done));
    workspaces(&designs, &[WorkspaceSettings::paper()], &batch).unwrap();
    assert_eq!(done.into_inner().unwrap(), (1..=designs.len()).collect::<Vec<_>>());
}

#[test]
fn maps_agree_with_pose_by_pose_analysis() {
    let mut n_beyond_servo = 0;
    for l in linkages() {
        let settings = WorkspaceSettings::from_degrees(30.0, 2.5, 21.0).unwrap();
        let report = l.workspace(&settings, Maps, &()).unwrap();
        let g = settings.grid;
        let (mut n_valid, mut lambda_sum, mut checked, n_beyond_before) = (0, 0.0, 0, n_beyond_servo);
        for i in 0..g.phi1.len {
            for j in 0..g.phi2.len {
                let k = i * g.phi2.len + j;
                let m = &report.maps;
                match l.analyze(g.pose(i, j)) {
                    Err(_) => {
                        assert!(!m.real[k] && !m.valid[k] && !m.beyond_servo[k] && m.lambda[k].is_nan());
                    }
                    Ok(pose) => {
                        assert!(m.real[k]);
                        let valid = l.within_limits(&pose.joint_angles, pose.alpha, settings.joint_limit);
                        assert_eq!(m.valid[k], valid, "at {:?}", g.pose(i, j));
                        let beyond = l.each_servo_within(pose.alpha).contains(&false);
                        assert_eq!(m.beyond_servo[k], beyond, "at {:?}", g.pose(i, j));
                        n_beyond_servo += usize::from(beyond);
                        assert!((m.max_joint_angle[k] - pose.max_joint_angle()).abs() < 1e-7);
                        checked += 1;
                        assert!((m.lambda[k] - pose.lambda.unwrap()).abs() < 1e-9 * pose.lambda.unwrap());
                        assert!((m.det_jx[k] - pose.det_jx()).abs() < 1e-9 * pose.det_jx().abs().max(1.0));
                        assert!((m.det_jq[k] - pose.det_jq()).abs() < 1e-9 * pose.det_jq().abs().max(1.0));
                        if valid {
                            n_valid += 1;
                            lambda_sum += pose.lambda.unwrap();
                        }
                    }
                }
            }
        }
        assert_eq!(report.summary.n_valid, n_valid);
        assert_eq!(report.summary.n_beyond_servo, n_beyond_servo - n_beyond_before);
        assert_eq!(report.summary.n_total, g.len());
        assert!(checked > 50, "only {checked} real poses");
        if n_valid > 0 {
            let eta = lambda_sum / n_valid as f64;
            assert!((report.summary.eta.unwrap() - eta).abs() < 1e-12 * eta);
        } else {
            assert_eq!(report.summary.eta, None);
        }
    }
    assert!(n_beyond_servo > 20, "only {n_beyond_servo} poses beyond servo travel");
}

#[test]
fn grid_axes_are_what_they_say() {
    let g = Grid::paper_workspace();
    assert_eq!((g.phi1.len, g.phi2.len, g.len()), (101, 101, 10201));
    assert!((g.phi1.value(0) + 25f64.to_radians()).abs() < 1e-15);
    assert!((g.phi1.value(100) - 25f64.to_radians()).abs() < 1e-14);
    assert_eq!(Grid::paper_real_region().len(), 181 * 181);
}

#[test]
fn grids_beyond_any_use_are_refused_and_long_calls_stop() {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    // 1e-5 deg steps over +-25 deg: 2.5e13 poses, which the per-axis cap allows.
    let huge = WorkspaceSettings::from_degrees(25.0, 0.001, 21.0).unwrap();
    let e = linkage.workspace(&huge, Summary, &()).unwrap_err();
    assert!(e.to_string().contains("over the limit"), "{e}");
    assert!(linkage.workspace(&huge, Maps, &()).is_err());
    let fit = linkage_core::fk::PolynomialFit::fit(
        &linkage,
        linkage_core::fk::FitSettings { degree: 2, range_deg: 25.0, step_deg: 0.001 },
    )
    .unwrap_err();
    assert!(fit.to_string().contains("take a larger step"), "{fit}");
    let stop = std::sync::atomic::AtomicBool::new(false);
    let paper = WorkspaceSettings::paper();
    assert_eq!(linkage.workspace(&paper, Summary, &stop).unwrap(), linkage.workspace(&paper, Summary, &()).unwrap());
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    assert_eq!(linkage.workspace(&paper, Summary, &stop), Err(LinkageError::Interrupted));
}

/// A singular pose is not valid: across designs and wide grids every valid point's lambda is finite, so is
/// eta, and the singular points are counted apart.
#[test]
fn singular_poses_are_not_valid() {
    for linkage in crate::common::general_joint_linkages(4, 11) {
        let settings = WorkspaceSettings {
            joint_limit: f64::INFINITY,
            ..WorkspaceSettings::from_degrees(60.0, 1.0, 90.0).unwrap()
        };
        let r = linkage.workspace(&settings, Maps, &()).unwrap();
        let m = &r.maps;
        let valid_finite = (0..m.valid.len()).filter(|&i| m.valid[i] && m.lambda[i].is_finite()).count();
        let valid = m.valid.iter().filter(|&&v| v).count();
        assert_eq!((valid, valid_finite), (r.summary.n_valid, r.summary.n_valid));
        assert!(r.summary.eta.is_none_or(f64::is_finite));
        let real_singular = (0..m.real.len()).filter(|&i| m.real[i] && m.lambda[i] == f64::INFINITY).count();
        assert_eq!(real_singular, r.summary.n_valid_singular);
    }
}

/// The real-solution map on its own is the `real` map of the six, for symmetric and general designs, on a
/// square grid and a lopsided one (no mirror rows); a buffer of the wrong length is refused.
#[test]
fn real_region_is_the_real_map_of_the_six() {
    let axis =
        |lo: f64, hi: f64| linkage_core::workspace::Axis::new(lo.to_radians(), hi.to_radians(), 1f64.to_radians());
    let lopsided = Grid { phi1: axis(-40.0, 25.0).unwrap(), phi2: axis(-20.0, 30.0).unwrap() };
    let mut mixed = 0;
    for l in linkages() {
        for grid in [Grid::paper_real_region(), lopsided] {
            let settings = WorkspaceSettings { grid, joint_limit: 21f64.to_radians() };
            let maps = l.workspace(&settings, Maps, &()).unwrap().maps;
            let mut real = vec![false; grid.len()];
            let s = l.workspace(&settings, RealInto::new(&mut real[..]), &()).unwrap();
            assert_eq!((real.clone(), s), (maps.real, l.workspace(&settings, Summary, &()).unwrap()));
            mixed += (real.contains(&true) && real.contains(&false)) as usize;
        }
        let err = l.workspace(&WorkspaceSettings::paper(), RealInto::new(&mut [false; 3][..]), &()).unwrap_err();
        assert!(err.to_string().contains("real map length"), "{err}");
    }
    assert!(mixed >= linkages().len(), "maps with both real and not-real poses: {mixed}");
}
