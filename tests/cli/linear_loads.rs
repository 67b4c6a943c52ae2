//! Gait analysis and actuator sizing of linear and mixed linkages through the command line: each chain's
//! values in its own units (a servo's deg, deg/s and N m; a linear actuator's mm, mm/s and N), limits taken
//! per kind, and `fit` and `solvers` on linear designs.

use serde_json::Value;

use crate::{f, linkage, scratch_in, text};

const LINEAR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/linear-example.toml");
const MIXED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/mixed-example.toml");
const GAIT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gait/angles_moments_falisse2019_subject1_gait15.csv");

fn json(args: &[&str]) -> (Option<i32>, Value) {
    let out = linkage(args);
    assert!(out.status.code().is_some_and(|c| c < 2), "{args:?}: {}", text(&out.stderr));
    (out.status.code(), serde_json::from_slice(&out.stdout).unwrap())
}

/// `gait` gives a linear actuator's positions in mm and its speeds in mm/s: the position is `ik`'s at the
/// sample's pose, and the speed the central difference of the positions.
#[test]
fn gait_speaks_millimetres_for_a_linear_actuator() {
    let (code, g) = json(&["gait", "--linkage", MIXED, "--file", GAIT, "--no-fit", "--json"]);
    assert_eq!(code, Some(0));
    let samples = g["samples"].as_array().unwrap();
    let s = &samples[40];
    assert!(s.get("alpha2_deg").is_none() && s.get("alpha1_mm").is_none(), "{s}");
    let (pitch, roll) = (format!("{}", f(&s["phi1_deg"])), format!("{}", f(&s["phi2_deg"])));
    let (_, ik) = json(&["ik", "--linkage", MIXED, "--pitch", &pitch, "--roll", &roll, "--json"]);
    assert!((f(&s["alpha1_deg"]) - f(&ik["alpha1_deg"])).abs() < 1e-9, "{s} {ik}");
    assert!((f(&s["alpha2_mm"]) - f(&ik["alpha2_mm"])).abs() < 1e-9, "{s} {ik}");
    let (before, after) = (&samples[39], &samples[41]);
    let dt = f(&after["t_s"]) - f(&before["t_s"]);
    let central = (f(&after["alpha2_mm"]) - f(&before["alpha2_mm"])) / dt;
    assert!((f(&s["alpha2_speed_mm_s"]) - central).abs() < 1e-6 * central.abs().max(1.0), "{s}");
    let m = &g["summary"];
    assert!(m.get("peak_servo_speed_deg_s").is_none(), "a servo's and an actuator's speeds do not compare: {m}");
    assert!(f(&m["alpha2_peak_speed_mm_s"]) >= f(&s["alpha2_speed_mm_s"]).abs());
    let (_, lin) = json(&["gait", "--linkage", LINEAR, "--file", GAIT, "--no-fit", "--json"]);
    let peak = f(&lin["summary"]["peak_servo_speed_mm_s"]);
    assert_eq!(peak, f(&lin["summary"]["alpha1_peak_speed_mm_s"]).max(f(&lin["summary"]["alpha2_peak_speed_mm_s"])));
    let csv = text(&linkage(&["gait", "--linkage", MIXED, "--file", GAIT, "--no-fit", "--csv"]).stdout);
    assert!(csv.lines().next().unwrap().contains("alpha1_deg,alpha2_mm,alpha1_speed_deg_s,alpha2_speed_mm_s"));
}

/// `torque` gives a linear actuator's force in N and speed in mm/s, with power `F v / 1000` W; its limits are
/// `--linear-*`, a servo's `--servo-*`, and a flag for a kind the linkage lacks is a usage error naming it.
#[test]
fn torque_gives_forces_in_newtons_and_takes_limits_per_kind() {
    let base = ["torque", "--linkage", LINEAR, "--gait", GAIT, "--mass", "40", "--joint-limit", "40", "--json"];
    let (code, r) = json(&base);
    assert_eq!(code, Some(0));
    let mut checked = 0;
    for s in r["samples"].as_array().unwrap() {
        let (Some(force), Some(speed)) = (s["force_n"].as_array(), s["speed_mm_s"].as_array()) else { continue };
        for k in 0..2 {
            let (fk, vk, pk) = (f(&force[k]), f(&speed[k]), f(&s["power_w"][k]));
            assert!((pk - fk * vk / 1000.0).abs() <= 1e-5 * pk.abs().max(1.0), "{s}");
        }
        checked += 1;
    }
    assert!(checked > 100);
    let servo = &r["servos"][0];
    assert_eq!(servo["kind"], "linear");
    let peak = f(&servo["peak_force_n"]);
    assert!((100.0..3000.0).contains(&peak), "{servo}");
    assert!(servo.get("peak_torque_nm").is_none() && servo["peak_speed_mm_s"].is_number(), "{servo}");
    let tight = format!("{}", 0.5 * peak);
    let (code, no) = json(&[&base[..], &["--linear-force", &tight]].concat());
    assert_eq!(code, Some(1), "an actuator that cannot carry the gait is a no");
    assert_eq!(no["servos"][0]["within"], false);
    assert!(f(&no["servos"][0]["force_margin"]) < 0.0);
    let roomy = format!("{}", 2.0 * peak);
    let (code, yes) = json(&[&base[..], &["--linear-force", &roomy, "--linear-speed", "1000"]].concat());
    assert_eq!(code, Some(0), "{}", yes["servos"]);
    // The servo's flags on a linkage of linear actuators, and the other way round: exit 2, naming the flag.
    for (design, flag) in [(["--linkage", LINEAR], "--servo-torque"), (["--design", "paper-3"], "--linear-force")] {
        let out = linkage(&[&["torque", "--gait", GAIT, flag, "10"][..], &design[..]].concat());
        assert_eq!(out.status.code(), Some(2), "{flag}");
        assert!(text(&out.stderr).contains(&format!("{flag} 10")), "{}", text(&out.stderr));
    }
    let out = linkage(&["torque", "--linkage", LINEAR, "--gait", GAIT, "--linear-stall-force", "10"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--linear-no-load-speed"), "{}", text(&out.stderr));
}

/// A mixed linkage: the servo's values under deg and N m keys, the actuator's under mm and N, in the JSON,
/// the CSV and the text; `plot torque` draws one panel per kind.
#[test]
fn a_mixed_linkage_reports_each_actuator_in_its_units() {
    let base = ["torque", "--linkage", MIXED, "--gait", GAIT, "--mass", "40", "--joint-limit", "40"];
    let (_, r) = json(&[&base[..], &["--json"]].concat());
    let s = &r["samples"][60];
    for key in ["alpha1_deg", "alpha2_mm", "alpha1_speed_deg_s", "alpha2_speed_mm_s", "torque1_nm", "force2_n"] {
        assert!(s[key].is_number(), "{key}: {s}");
    }
    assert!(f(&r["servos"][0]["peak_torque_nm"]) > 0.0 && f(&r["servos"][1]["peak_force_n"]) > 0.0);
    let csv = text(&linkage(&[&base[..], &["--csv"]].concat()).stdout);
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .contains("alpha1_deg,alpha2_mm,alpha1_speed_deg_s,alpha2_speed_mm_s,torque1_nm,force2_n"));
    let out = text(&linkage(&base).stdout);
    assert!(out.contains("servo 1   peak torque") && out.contains("actuator 2 peak force"), "{out}");
    let svg = scratch_in("linear-loads", "mixed-torque.svg");
    let plot = linkage(
        &[
            &["plot", "torque", "--linkage", MIXED, "--gait", GAIT, "--joint-limit", "40"][..],
            &["--servo-torque", "40", "--linear-force", "900", "--out", svg.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(plot.status.success(), "{}", text(&plot.stderr));
    let picture = std::fs::read_to_string(&svg).unwrap();
    for label in ["servo 1", "actuator 2", "servo torque, N m", "actuator force, N", "actuator speed, mm/s"] {
        assert!(picture.contains(label), "{label}");
    }
}

/// `fit` and `solvers` run on a linear design; the fit's box is in mm.
#[test]
fn fit_and_solvers_run_on_linear_designs() {
    let (code, fit) = json(&["fit", "--linkage", LINEAR, "--degree", "4", "--json"]);
    assert_eq!(code, Some(0));
    let b = fit["alpha1_box_mm"].as_array().unwrap();
    assert!(f(&b[0]) < f(&b[1]) && f(&b[0]) > 0.0, "{fit}");
    assert!(f(&fit["test_grid_error"]["max_deg"]) < 0.05, "{fit}");
    let (code, solvers) = json(&["solvers", "--linkage", MIXED, "--range", "5", "--step", "1", "--json"]);
    assert_eq!(code, Some(0));
    assert!(solvers.to_string().contains("exact"), "{solvers}");
}
