//! `linkage gait` through the built binary: per-sample numbers against `linkage ik`, the summary against
//! the samples, the fitted scale against the workspace test, and malformed files.

use serde_json::Value;

use crate::{f, linkage, temp_file, ANKLE, HIP};

fn json(args: &[&str]) -> Value {
    let out = linkage(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// `(inside, max joint angle)` of one pose by `linkage ik`, the single-pose route.
fn ik_inside(design: &str, phi1: f64, phi2: f64, limit: f64) -> (bool, Option<Value>) {
    let out = linkage(&["ik", "--design", design, "--phi1", &phi1.to_string(), "--phi2", &phi2.to_string(), "--json"]);
    if !out.status.success() {
        assert!(String::from_utf8_lossy(&out.stderr).contains("unreachable"));
        return (false, None);
    }
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Within the limit as the library counts it: up to its tolerance beyond.
    (f(&v["max_joint_angle_deg"]) <= limit + linkage_core::JOINT_LIMIT_TOLERANCE.to_degrees(), Some(v))
}

#[test]
fn samples_match_single_pose_ik_and_the_summary_matches_the_samples() {
    let r = json(&["gait", "--design", "paper-2", "--file", ANKLE, "--json", "--no-fit"]);
    assert_eq!(r["joint"], "ankle");
    assert_eq!(r["time_base"], "percent");
    let samples = r["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 100);
    for k in [0, 37, 61, 99] {
        let s = &samples[k];
        let (inside, ik) = ik_inside("paper-2", f(&s["phi1_deg"]), f(&s["phi2_deg"]), 21.0);
        assert_eq!(s["inside"].as_bool().unwrap(), inside, "sample {k}");
        let ik = ik.expect("the main ankle gait is reachable");
        for key in ["alpha1_deg", "alpha2_deg", "lambda", "max_joint_angle_deg"] {
            assert!((f(&s[key]) - f(&ik[key])).abs() < 1e-9, "sample {k} {key}: {} vs {}", s[key], ik[key]);
        }
    }
    // The file's dorsiflexion column is phi2 (SPEC section 9).
    assert!((f(&samples[0]["phi2_deg"]) - 3.68135485).abs() < 1e-9);
    assert!((f(&samples[0]["phi1_deg"]) - 5.85410701).abs() < 1e-9);

    let m = &r["summary"];
    let inside: Vec<&Value> = samples.iter().filter(|s| s["inside"].as_bool().unwrap()).collect();
    assert_eq!(m["n_inside"].as_u64().unwrap() as usize, inside.len());
    assert!((f(&m["fraction_inside"]) - inside.len() as f64 / 100.0).abs() < 1e-15);
    if !inside.is_empty() {
        let mean = inside.iter().map(|s| f(&s["lambda"])).sum::<f64>() / inside.len() as f64;
        let peak = inside.iter().map(|s| f(&s["lambda"])).fold(0.0, f64::max);
        assert!((f(&m["mean_lambda"]) - mean).abs() < 1e-12);
        assert_eq!(f(&m["peak_lambda"]), peak);
    }
    let peak_speed = samples
        .iter()
        .flat_map(|s| [f(&s["alpha1_speed_deg_s"]).abs(), f(&s["alpha2_speed_deg_s"]).abs()])
        .fold(0.0, f64::max);
    assert!((f(&m["peak_servo_speed_deg_s"]) - peak_speed).abs() < 1e-9 * peak_speed);
    let largest = samples.iter().map(|s| f(&s["max_joint_angle_deg"])).fold(0.0, f64::max);
    assert!((f(&m["largest_joint_angle_deg"]) - largest).abs() < 1e-12);
    assert_eq!(f(&samples[m["worst_sample"].as_u64().unwrap() as usize]["max_joint_angle_deg"]), largest);
}

/// A servo speed is the change of its angle over the change of time: a central difference of neighbouring
/// samples must agree to the accuracy of the differences, and halving the cycle doubles every speed.
#[test]
fn servo_speeds_follow_the_angles_and_the_cycle_time() {
    let slow = json(&["gait", "--design", "paper-2", "--file", ANKLE, "--json", "--no-fit", "--cycle-s", "2"]);
    let fast = json(&["gait", "--design", "paper-2", "--file", ANKLE, "--json", "--no-fit", "--cycle-s", "1"]);
    let (s, q) = (slow["samples"].as_array().unwrap(), fast["samples"].as_array().unwrap());
    for k in 1..99 {
        let (a, b) = (f(&s[k]["alpha2_speed_deg_s"]), f(&q[k]["alpha2_speed_deg_s"]));
        assert!((2.0 * a - b).abs() < 1e-9 * (1.0 + b.abs()), "sample {k}");
        let dt = f(&q[k + 1]["t_s"]) - f(&q[k - 1]["t_s"]);
        let central = (f(&q[k + 1]["alpha2_deg"]) - f(&q[k - 1]["alpha2_deg"])) / dt;
        // Equal spacing (to the file's 4 decimals): the three-point formula is this central difference.
        assert!((central - b).abs() < 1e-3 * (1.0 + b.abs()), "sample {k}: {central} vs {b}");
    }
    // 1.0101 % steps over a 1 s cycle.
    assert!((f(&q[1]["t_s"]) - 0.010101).abs() < 1e-9);
}

/// The fitted amplitude scale leaves every sample inside (checked pose by pose with `linkage ik`), and a
/// slightly larger scale does not; the fitted offset is reported with its headroom.
#[test]
fn fitted_scale_is_the_edge_of_the_workspace() {
    // Solution 1 (the built prototype) has the smallest workspace of the paper's designs.
    let design = "paper-1";
    let r = json(&["gait", "--design", design, "--file", ANKLE, "--json"]);
    let fit = &r["fit"]["scale"];
    let scale = f(&fit["scale"]);
    assert!(!fit["capped"].as_bool().unwrap());
    assert!(scale > 0.0);
    let (c1, c2) = (f(&fit["center_phi1_deg"]), f(&fit["center_phi2_deg"]));
    let samples = r["samples"].as_array().unwrap();
    let n = samples.len() as f64;
    assert!((c1 - samples.iter().map(|s| f(&s["phi1_deg"])).sum::<f64>() / n).abs() < 1e-9);
    let all_inside = |s: f64| {
        samples.iter().all(|p| {
            let phi1 = c1 + s * (f(&p["phi1_deg"]) - c1);
            let phi2 = c2 + s * (f(&p["phi2_deg"]) - c2);
            ik_inside(design, phi1, phi2, 21.0).0
        })
    };
    assert!(all_inside(scale * (1.0 - 1e-7)), "scale {scale} must fit");
    assert!(!all_inside(scale * (1.0 + 1e-5)), "scale {scale} must be the largest");
    let off = &r["fit"]["offset"];
    assert!(f(&off["headroom"]) >= scale);
    let fits = off["fits"].as_bool().unwrap();
    assert_eq!(fits, f(&off["fraction_inside"]) == 1.0);
    if f(&off["headroom"]) >= 1.0 {
        assert!(fits, "headroom >= 1 means the shifted gait fits");
    }
}

#[test]
fn hip_files_are_recognised_and_text_and_csv_outputs_work() {
    let r = json(&["gait", "--design", "paper-3", "--file", HIP, "--json", "--no-fit"]);
    assert_eq!(r["joint"], "hip");
    assert_eq!(r["columns"]["phi2"], "hip_flexion_r_deg");
    let out = linkage(&["gait", "--design", "paper-3", "--file", HIP, "--joint", "hip", "--csv", "--no-fit"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 101);
    assert!(lines[0].starts_with("percent_gait_cycle,t_s,phi1_deg,phi2_deg"));
    let cols = lines[0].split(',').count();
    assert!(lines[1..].iter().all(|l| l.split(',').count() == cols));
    let out = linkage(&["gait", "--a", "60", "--c", "3", "--l2", "62", "--file", ANKLE]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["inside ", "worst ", "peak speed", "fit scale", "fit shift"] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn malformed_files_are_errors_naming_line_and_column() {
    let header = "percent_gait_cycle,ankle_dorsiflexion_r_deg,subtalar_inversion_r_deg\n";
    let cases = [
        (
            "missing_column.csv",
            "percent_gait_cycle,ankle_dorsiflexion_r_deg\n0,1\n".to_string(),
            vec!["line 1", "subtalar_inversion_r_deg", "no such column"],
        ),
        ("non_numeric.csv", format!("{header}0,1,2\n50,abc,3\n"), vec!["line 3", "ankle_dorsiflexion_r_deg", "abc"]),
        ("empty.csv", String::new(), vec!["line 0", "empty"]),
        ("header_only.csv", header.to_string(), vec!["no samples"]),
        ("short_row.csv", format!("{header}0,1,2\n50,1\n"), vec!["line 3", "2 cells"]),
        (
            "backward_time.csv",
            format!("{header}0,1,2\n50,1,2\n40,1,2\n"),
            vec!["line 4", "percent_gait_cycle", "does not increase"],
        ),
    ];
    for (name, contents, needles) in cases {
        let path = temp_file(name, &contents);
        let out = linkage(&["gait", "--design", "paper-2", "--file", path.to_str().unwrap(), "--joint", "ankle"]);
        assert_eq!(out.status.code(), Some(1), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error: "), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err}");
        }
    }
    let out = linkage(&["gait", "--design", "paper-2", "--file", "/nonexistent/gait.csv"]);
    assert_eq!(out.status.code(), Some(1));
    let out = linkage(&["gait", "--design", "paper-2", "--file", ANKLE, "--cycle-s", "0"]);
    assert_eq!(out.status.code(), Some(2), "a bad flag value is a usage error");
    // A cycle so short that the speeds overflow: refused, not NaN speeds.
    let out = linkage(&["gait", "--design", "paper-2", "--file", ANKLE, "--cycle-s", "1e-290", "--no-fit"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("1e-290"));
}
