//! Numbers in the CLI's errors and reports through the built binary: huge and tiny values in exponent
//! form (`1e300`, not 301 digits), and servo loads of huge moments finite.

use crate::{linkage, temp_file, text};

/// No number of the text is written with more than 16 digits in a row.
fn assert_short(what: &str, s: &str) {
    let longest = s.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
    assert!(longest <= 16, "{what}: a number of {longest} digits in {s}");
}

#[test]
fn ik_of_a_huge_or_tiny_angle_prints_it_in_exponent_form() {
    let out = linkage(&["ik", "--design", "paper-1", "--phi1", "1e300", "--phi2", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("phi1 = 1.0000e300 deg, phi2 = 0.0000 deg"), "{err}");
    assert_short("ik --phi1 1e300", &err);
    let out = linkage(&["ik", "--design", "paper-1", "--phi1", "-1e20", "--phi2", "0", "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let message = json["error"].as_str().unwrap();
    assert!(message.contains("phi1 = -1.0000e20 deg"), "{message}");
    let out = linkage(&["ik", "--design", "paper-1", "--phi1", "1e-300", "--phi2", "0"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report = text(&out.stdout);
    assert!(report.contains("pose      phi1 = 1e-300 deg, phi2 = 0 deg"), "{report}");
    assert_short("ik --phi1 1e-300", &report);
}

#[test]
fn fk_of_a_huge_servo_angle_prints_it_in_exponent_form() {
    let out = linkage(&["fk", "--design", "paper-1", "--alpha1", "1e300", "--alpha2", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("at alpha1 = 1e300 deg, alpha2 = 0 deg"), "{err}");
    assert_short("fk --alpha1 1e300", &err);
    let out = linkage(&["fk", "--design", "paper-1", "--alpha1", "1e-300", "--alpha2", "0"]);
    let report = text(&out.stdout);
    assert!(report.contains("servos    alpha1 = 1e-300 deg, alpha2 = 0 deg"), "{report}");
    assert_short("fk --alpha1 1e-300", &report);
}

#[test]
fn torque_margins_and_bad_limits_are_short() {
    let gait = "data/gait/angles_moments_falisse2019_subject1_gait15.csv";
    let base = ["torque", "--design", "paper-3", "--gait", gait, "--joint-limit", "40"];
    let out = linkage(&[&base[..], &["--servo-torque", "1e-300"]].concat());
    assert_eq!(out.status.code(), Some(1), "servos of 1e-300 N m carry nothing");
    let report = text(&out.stdout);
    let margin = report.lines().find(|l| l.contains("torque margin")).expect("a margin line");
    // The peak torque over 1e-300 N m: a margin of about -1e303, as a percentage -1e305.
    assert!(margin.contains("torque margin -") && margin.contains("e30"), "{margin}");
    assert_short("torque --servo-torque 1e-300", &report);
    let out = linkage(&[&base[..], &["--servo-torque", "-1e300"]].concat());
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("-1e300 must be > 0"), "{err}");
    assert_short("torque --servo-torque -1e300", &err);
    let out = linkage(&[&base[..], &["--mass", "1e300"]].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("1e300 must be at most 1e6 kg"), "{}", text(&out.stderr));
}

#[test]
fn argument_and_file_errors_print_huge_values_short() {
    for (flag, value) in [("--a", "1e300"), ("--c", "-1e300"), ("--l2", "1e-300")] {
        let mut args = vec!["ik", "--phi1", "0", "--phi2", "0", "--a", "60", "--c", "0", "--l2", "34"];
        let at = args.iter().position(|a| *a == flag).unwrap();
        args[at + 1] = value;
        let out = linkage(&args);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let err = text(&out.stderr);
        assert!(err.contains(&format!("{value} must")), "{flag} {value}: {err}");
        assert_short(flag, &err);
    }
    let file = temp_file("huge_time.csv", "time_s,a,b\n2e300,1,2\n1e300,1,2\n");
    let out = linkage(&[
        "gait",
        "--design",
        "paper-2",
        "--file",
        file.to_str().unwrap(),
        "--phi1-col",
        "a",
        "--phi2-col",
        "b",
    ]);
    let err = text(&out.stderr);
    assert!(err.contains("line 3, column time_s: 1e300 does not increase (previous 2e300)"), "{err}");
    let design = temp_file("huge_rod.toml", "[[chain]]\nrod = 1e300\n");
    let out = linkage(&["ik", "--linkage", design.to_str().unwrap(), "--phi1", "0", "--phi2", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert_short("rod = 1e300", &text(&out.stderr));
}

/// Moments of 1e200 N m: finite torques, and a finite RMS in the JSON and the text (not `null`, `inf`).
#[test]
fn servo_rms_of_huge_moments_is_finite() {
    let mut csv = String::from("time_s,ankle_dorsiflexion_r_deg,subtalar_inversion_r_deg,ankle_dorsiflexion_r_moment_nm,subtalar_inversion_r_moment_nm\n");
    for i in 0..5 {
        csv.push_str(&format!("{},{},{},{}e200,{}e200\n", 0.01 * i as f64, i, -(i as f64), 1 + i, 2 - i));
    }
    let file = temp_file("huge_moments.csv", &csv);
    let args = ["torque", "--design", "paper-3", "--gait", file.to_str().unwrap(), "--joint-limit", "40"];
    let out = linkage(&[&args[..], &["--json"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for servo in json["servos"].as_array().unwrap() {
        let (rms, peak) = (servo["rms_torque_nm"].as_f64().unwrap(), servo["peak_torque_nm"].as_f64().unwrap());
        assert!(rms.is_finite() && rms > 1e199 && rms <= peak, "{servo}");
    }
    let report = text(&linkage(&args).stdout);
    assert!(report.contains("RMS ") && !report.contains("RMS inf"), "{report}");
    assert_short("torque of 1e200 N m", &report);
}
