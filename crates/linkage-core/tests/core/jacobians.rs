//! Analytic Jacobians against central finite differences; `J`, `lambda` and joint angles against
//! independent routes.

use crate::common::{linkages, poses, rng};
use linkage_core::nalgebra::{Matrix2, Vector2, Vector3};
use linkage_core::{FootAngles, Linkage, PaperDesign, ServoAngles};
use rand::Rng;

const H: f64 = 1e-6;

fn fd_jacobians(l: &Linkage, phi: FootAngles, alpha: ServoAngles) -> (Matrix2<f64>, Matrix2<f64>) {
    let f = |p: FootAngles, a: ServoAngles| Vector2::from(l.closure_residuals(p, a));
    let mut jx = Matrix2::zeros();
    let mut jq = Matrix2::zeros();
    let d = |v: Vector2<f64>, w: Vector2<f64>| (v - w) / (2.0 * H);
    jx.set_column(
        0,
        &d(f(FootAngles::new(phi.phi1 + H, phi.phi2), alpha), f(FootAngles::new(phi.phi1 - H, phi.phi2), alpha)),
    );
    jx.set_column(
        1,
        &d(f(FootAngles::new(phi.phi1, phi.phi2 + H), alpha), f(FootAngles::new(phi.phi1, phi.phi2 - H), alpha)),
    );
    jq.set_column(
        0,
        &d(
            f(phi, ServoAngles::new(alpha.alpha1 + H, alpha.alpha2)),
            f(phi, ServoAngles::new(alpha.alpha1 - H, alpha.alpha2)),
        ),
    );
    jq.set_column(
        1,
        &d(
            f(phi, ServoAngles::new(alpha.alpha1, alpha.alpha2 + H)),
            f(phi, ServoAngles::new(alpha.alpha1, alpha.alpha2 - H)),
        ),
    );
    (jx, jq)
}

#[test]
fn analytic_jacobians_match_central_differences_anywhere() {
    let mut r = rng(21);
    for l in linkages() {
        // The size of the residuals' derivatives: rod times lever (a linear chain's length times its foot lever).
        let neutral = l.neutral_servo_angles();
        let size = |k: usize, c: &linkage_core::Chain| match c.spec().crank() {
            Some(c) => c.l * (c.r.norm() + c.p.norm()),
            None => [neutral.alpha1, neutral.alpha2][k] * (1.0 + c.foot_point().norm()),
        };
        let scale = l.chains().iter().enumerate().map(|(k, c)| size(k, c)).fold(0.0, f64::max);
        for phi in poses(22, 300, 40.0) {
            // Also at non-assembled (phi, alpha): the Jacobians are those of the residual functions.
            let alpha = ServoAngles::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0));
            let (jx, jq) = l.jacobians(phi, alpha);
            let (fx, fq) = fd_jacobians(&l, phi, alpha);
            assert!((jx - fx).amax() < 1e-6 * scale, "Jx {jx} vs {fx}");
            assert!((jq - fq).amax() < 1e-6 * scale, "Jq {jq} vs {fq}");
            // Each equation depends on its own servo only: eq1 on alpha2, eq2 on alpha1.
            assert_eq!(jq[(0, 0)], 0.0);
            assert_eq!(jq[(1, 1)], 0.0);
        }
    }
}

/// `d alpha / d phi` by central differences of the closed-form IK.
fn fd_ik_jacobian(l: &Linkage, phi: FootAngles) -> Option<Matrix2<f64>> {
    let h = 1e-6;
    let g = |p: FootAngles| l.ik(p).ok().map(|a| Vector2::new(a.alpha1, a.alpha2));
    let c0 = (g(FootAngles::new(phi.phi1 + h, phi.phi2))? - g(FootAngles::new(phi.phi1 - h, phi.phi2))?) / (2.0 * h);
    let c1 = (g(FootAngles::new(phi.phi1, phi.phi2 + h))? - g(FootAngles::new(phi.phi1, phi.phi2 - h))?) / (2.0 * h);
    Some(Matrix2::from_columns(&[c0, c1]))
}

#[test]
fn velocity_jacobian_inverts_the_ik_derivative() {
    let mut checked = 0;
    for l in linkages() {
        for phi in poses(23, 300, 25.0) {
            let Ok(alpha) = l.ik(phi) else { continue };
            let Some(dalpha_dphi) = fd_ik_jacobian(&l, phi) else { continue };
            let Ok(j) = l.velocity_jacobian(phi, alpha) else { continue };
            // Skip the neighbourhood of singularities, where differences are meaningless.
            if dalpha_dphi.amax() > 50.0 || j.amax() > 50.0 {
                continue;
            }
            let should_be_identity = j * dalpha_dphi;
            assert!((should_be_identity - Matrix2::identity()).amax() < 1e-6, "{should_be_identity}");
            // lambda = |J^T (1,1)| / sqrt 2, with J = (d alpha/d phi)^-1 from differences.
            let j_fd = dalpha_dphi.try_inverse().unwrap();
            // A linear actuator's column of J is scaled by its lever arm (docs/model.md, Torque ratio).
            let scale = Matrix2::from_diagonal(&Vector2::from(l.lambda_scales()));
            let lambda_fd = (scale * j_fd.transpose() * Vector2::new(1.0, 1.0)).norm() / 2f64.sqrt();
            let lambda = l.torque_ratio(phi).unwrap();
            assert!((lambda - lambda_fd).abs() < 1e-6 * lambda.max(1.0), "{lambda} vs {lambda_fd}");
            checked += 1;
        }
    }
    assert!(checked > 1500, "checked {checked}");
}

#[test]
fn servo_torques_do_the_same_virtual_work() {
    // T_M . alpha' = T_a . phi' for any motion: the virtual-work statement behind T_M = J^T T_a.
    let l = PaperDesign::paper_solution_3().linkage().unwrap();
    let mut r = rng(24);
    for phi in poses(25, 100, 20.0) {
        let alpha = l.ik(phi).unwrap();
        let ta = Vector2::new(r.random_range(-5.0..5.0), r.random_range(-5.0..5.0));
        let tm = l.servo_torques(phi, ta).unwrap();
        let alpha_dot = Vector2::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0));
        let phi_dot = l.velocity_jacobian(phi, alpha).unwrap() * alpha_dot;
        assert!((tm.dot(&alpha_dot) - ta.dot(&phi_dot)).abs() < 1e-9 * (1.0 + ta.norm()));
    }
}

#[test]
fn joint_angles_match_a_direct_construction_for_the_paper_design() {
    // Paper design: rods lie along +x (foot to crank) at neutral; the crank housing turns with the crank
    // about z, the foot housing with the foot.
    let d = PaperDesign::paper_solution_2();
    let l = d.linkage().unwrap();
    let angle = |u: Vector3<f64>, v: Vector3<f64>| (u.dot(&v) / (u.norm() * v.norm())).clamp(-1.0, 1.0).acos();
    for phi in poses(26, 300, 25.0) {
        let Ok(pose) = l.analyze(phi) else { continue };
        let rot = linkage_core::nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), phi.phi1)
            * linkage_core::nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), phi.phi2);
        for (k, (alpha, z)) in [(pose.alpha.alpha1, d.b), (pose.alpha.alpha2, -d.b)].into_iter().enumerate() {
            let q =
                Vector3::new(d.l2, -d.c, z) + Vector3::new(-(d.a + d.c) * alpha.sin(), (d.a + d.c) * alpha.cos(), 0.0);
            let rod = q - rot * Vector3::new(0.0, d.a, z);
            assert!((rod.norm() - d.l2).abs() < 1e-9);
            let crank_housing = Vector3::new(alpha.cos(), alpha.sin(), 0.0);
            let foot_housing = rot * Vector3::x();
            assert!((pose.joint_angles[2 * k] - angle(rod, crank_housing)).abs() < 1e-9);
            assert!((pose.joint_angles[2 * k + 1] - angle(rod, foot_housing)).abs() < 1e-9);
        }
    }
}

#[test]
fn singular_jx_is_a_typed_error() {
    let jx = Matrix2::new(1.0, 2.0, 2.0, 4.0);
    let jq = Matrix2::new(0.0, 1.0, 1.0, 0.0);
    let e = linkage_core::velocity_jacobian_from(&jx, &jq).unwrap_err();
    assert!(matches!(e, linkage_core::LinkageError::Singular { matrix: "Jx", .. }), "{e}");
}
