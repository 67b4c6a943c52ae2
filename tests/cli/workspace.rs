//! `linkage workspace` through the built binary: the README's example, and bad design flags.

use crate::linkage;

#[test]
fn paper_design_2_gives_the_readme_figures() {
    let out = linkage(&["workspace", "--a", "60", "--c", "3", "--l2", "62"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for line in ["valid     3388 of 10201 poses", "W         0.3321", "eta       0.6959"] {
        assert!(text.contains(line), "{line:?} not in\n{text}");
    }
}

#[test]
fn bad_design_flags_are_usage_errors_naming_the_flag() {
    for (flag, value, why) in [
        ("--a", "-60", "must be > 0 mm"),
        ("--a", "2e6", "must be at most 1e6 mm"),
        ("--c", "-1", "must be >= 0 mm"),
        ("--l2", "nan", "not finite"),
        ("--b", "1e7", "must be at most 1e6 mm"),
        ("--l2", "1e-9", "must be at least 1e-6 mm"),
    ] {
        let mut args = vec!["workspace"];
        for (f, v) in [("--a", "60"), ("--c", "3"), ("--l2", "62")] {
            args.extend([f, if f == flag { value } else { v }]);
        }
        if flag == "--b" {
            args.extend([flag, value]);
        }
        let out = linkage(&args);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag) && err.contains(why), "{flag} {value}: {err}");
    }
    // Each flag within its bounds but a crank radius A + C above 1e6 mm: the model refuses the pair, a model
    // error (exit 1) naming it.
    let out = linkage(&["workspace", "--a", "6e5", "--c", "6e5", "--l2", "62"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("error: ") && err.contains("a + c"), "{err}");
}

/// Grids and ranges a user gets wrong are usage errors (exit 2) that name the flag.
#[test]
fn meaningless_grids_are_usage_errors() {
    for (args, says) in [
        (&["--range", "200"][..], "at most 180"),
        (&["--range", "0.1", "--step", "1"][..], "span from -0.1 to 0.1 deg"),
        (&["--step", "0.00125"][..], "over the limit"),
        (&["--joint-limit", "180"][..], "below 180"),
    ] {
        let mut all = vec!["workspace", "--design", "paper-2"];
        all.extend(args);
        let out = linkage(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

/// `ik` gives a verdict against the joint limits (and takes --joint-limit); an unreachable pose is exit 1 with
/// the rod change, and with --json still one JSON object on stdout.
#[test]
fn ik_gives_a_verdict_and_json_for_unreachable_poses() {
    let out = linkage(&["ik", "--design", "paper-2", "--q1", "30", "--q2", "0"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("not valid: outside the limits (crank1 24.202 > 21.000 deg"),
        "{text}"
    );
    let out = linkage(&["ik", "--design", "paper-2", "--q1", "30", "--q2", "0", "--joint-limit", "none", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["valid"].as_bool(), v["reachable"].as_bool()), (Some(true), Some(true)), "{v}");
    let out = linkage(&["ik", "--design", "paper-2", "--q1", "80", "--q2", "0", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["reachable"].as_bool(), v["chain"].as_u64()), (Some(false), Some(2)), "{v}");
    assert!((v["rod_change_mm"].as_f64().unwrap() - 36.678).abs() < 1e-3, "{v}");
}

/// A servo's travel (`servo_range_deg`) limits the workspace in `workspace` and in the `ik` verdict, which names
/// the servo.
#[test]
fn servo_travel_limits_the_workspace_and_the_verdict() {
    let paper = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-2.toml")).unwrap();
    let limited =
        paper.replacen("rod = 62.0", "rod = 62.0\nservo_range_deg = [-10.0, 12.5]\nservo_name = \"left_motor\"", 1);
    let path = std::env::temp_dir().join(format!("servo-travel-{}.toml", std::process::id()));
    std::fs::write(&path, limited).unwrap();
    let file = path.to_str().unwrap();
    let summary = |args: &[&str]| -> serde_json::Value {
        let out = linkage(&[args, &["--json"]].concat());
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (free, held) = (summary(&["workspace", "--design", "paper-2"]), summary(&["workspace", "--linkage", file]));
    let n = |v: &serde_json::Value, k: &str| v[k].as_u64().unwrap();
    assert_eq!(n(&free, "n_beyond_servo"), 0);
    assert!(n(&held, "n_beyond_servo") > 500, "{held}");
    assert_eq!(n(&held, "n_real"), n(&free, "n_real"));
    assert!(n(&held, "n_valid") + 500 < n(&free, "n_valid"), "{held} {free}");
    let v = summary(&["ik", "--linkage", file, "--q1", "0", "--q2", "-20"]);
    assert_eq!(v["valid"], serde_json::json!(false), "{v}");
    assert_eq!(v["servos_within_travel"], serde_json::json!([false, true]), "{v}");
    let out = linkage(&["ik", "--linkage", file, "--q1", "0", "--q2", "-20"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("left_motor") && text.contains("outside its travel [-10, 12.5] deg"), "{text}");
    let v = summary(&["ik", "--linkage", file, "--q1", "0", "--q2", "2"]);
    assert_eq!(v["valid"], serde_json::json!(true), "{v}");
    std::fs::remove_file(&path).ok();
}

/// The design file's joint names are flags (`--pitch` for `--q1`, `--pitch-range`, `--start-pitch`), and the
/// usage line and `--help` say so; the generic flags still work.
#[test]
fn angle_flags_take_the_design_files_joint_names() {
    let humanoid = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/humanoid-example.toml");
    let by_name = linkage(&["ik", "--linkage", humanoid, "--pitch", "-20", "--roll", "10", "--json"]);
    let generic = linkage(&["ik", "--linkage", humanoid, "--q1", "-20", "--q2", "10", "--json"]);
    assert!(by_name.status.success(), "{}", String::from_utf8_lossy(&by_name.stderr));
    assert_eq!(by_name.stdout, generic.stdout);
    let v: serde_json::Value = serde_json::from_slice(&by_name.stdout).unwrap();
    assert_eq!((v["pitch_deg"].as_f64(), v["roll_deg"].as_f64()), (Some(-20.0), Some(10.0)), "{v}");
    let help = linkage(&["ik", "--linkage", humanoid, "--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(text.contains("Usage: linkage ik [OPTIONS] --pitch <PITCH> --roll <ROLL>"), "{text}");
    assert!(text.contains("[aliases: --phi1, --q1]"), "{text}");
    let missing = linkage(&["ik", "--linkage", humanoid, "--pitch", "3"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("--roll <ROLL>"));
    let grid = ["workspace", "--linkage", humanoid, "--step", "0.5", "--json"];
    let by_name = linkage(&[&grid[..], &["--pitch-range", "-49.85:20.05", "--roll-range", "-20:20"]].concat());
    let generic = linkage(&[&grid[..], &["--q1-range", "-49.85:20.05", "--q2-range", "-20:20"]].concat());
    assert!(by_name.status.success(), "{}", String::from_utf8_lossy(&by_name.stderr));
    assert_eq!(by_name.stdout, generic.stdout);
    let v: serde_json::Value = serde_json::from_slice(&by_name.stdout).unwrap();
    assert_eq!(v["n_total"].as_u64(), Some(141 * 81), "{v}");
    let fk = linkage(&["fk", "--linkage", humanoid, "--alpha1", "5", "--alpha2", "5", "--start-pitch", "2", "--json"]);
    assert!(fk.status.success(), "{}", String::from_utf8_lossy(&fk.stderr));
    // Without a file, the paper's names.
    assert!(linkage(&["ik", "--design", "paper-2", "--phi1", "3", "--phi2", "1"]).status.success());
}

/// `fk` never returns a pose on the other elbow branch as an answer, lists exact's modes with their branches,
/// and refuses --fit without a polynomial method.
#[test]
fn fk_refuses_other_branch_poses_and_an_unused_fit() {
    let out = linkage(&["fk", "--design", "paper-2", "--alpha1", "90", "--alpha2", "90"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("other elbow configuration"), "{err}");
    // The servo angles of the message are the ones typed (firmware), also for a servo of sign -1.
    let humanoid = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/humanoid-example.toml");
    let out = linkage(&["fk", "--linkage", humanoid, "--alpha1", "0", "--alpha2", "120"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("servo angle 120.0000 deg; the IK there gives 43.5891 deg"), "{err}");
    let out =
        linkage(&["fk", "--design", "paper-2", "--alpha1", "10", "--alpha2", "-20", "--method", "exact", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let modes = v["solutions"].as_array().unwrap();
    assert!(modes.iter().any(|m| m["on_branch"] == serde_json::json!([true, true])), "{v}");
    assert!(modes.iter().any(|m| m["on_branch"] != serde_json::json!([true, true])), "{v}");
    let out = linkage(&["fk", "--design", "paper-2", "--alpha1", "10", "--alpha2", "20", "--fit", "f.json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--fit is used only by"));
}
