//! `linkage torque` and `linkage plot torque` through the built binary: the report's shape, the verdict in
//! the exit code, and bad flags.

use crate::linkage;

const GAIT: &str = "data/gait/angles_moments_falisse2019_subject1_gait15.csv";

#[test]
fn servo_limits_decide_the_exit_code() {
    let base = ["torque", "--design", "paper-3", "--gait", GAIT, "--mass", "30", "--joint-limit", "40", "--json"];
    let free = linkage(&base);
    assert_eq!(free.status.code(), Some(0), "{}", String::from_utf8_lossy(&free.stderr));
    let r: serde_json::Value = serde_json::from_slice(&free.stdout).unwrap();
    assert_eq!(r["samples"].as_array().unwrap().len(), 141);
    assert!((r["mass_scale"].as_f64().unwrap() - 30.0 / 62.0).abs() < 1e-15);
    let peak =
        r["servos"][0]["peak_torque_nm"].as_f64().unwrap().max(r["servos"][1]["peak_torque_nm"].as_f64().unwrap());
    let roomy = format!("{}", 2.0 * peak);
    let ok = linkage(&[&base[..], &["--servo-torque", &roomy]].concat());
    assert_eq!(ok.status.code(), Some(0));
    let tight = format!("{}", 0.5 * peak);
    let no = linkage(&[&base[..], &["--servo-torque", &tight]].concat());
    assert_eq!(no.status.code(), Some(1), "a servo that cannot carry the gait is a no");
    let r: serde_json::Value = serde_json::from_slice(&no.stdout).unwrap();
    assert!(r["servos"].as_array().unwrap().iter().any(|s| s["within"] == false));
    // At the paper's 21-degree joints some samples break a joint limit: reported, and a no.
    let outside = linkage(&["torque", "--design", "paper-3", "--gait", GAIT, "--json"]);
    assert_eq!(outside.status.code(), Some(1));
    let r: serde_json::Value = serde_json::from_slice(&outside.stdout).unwrap();
    assert!(!r["outside"].as_array().unwrap().is_empty());
    let csv = linkage(&["torque", "--design", "paper-3", "--gait", GAIT, "--joint-limit", "40", "--csv"]);
    assert_eq!(String::from_utf8_lossy(&csv.stdout).lines().count(), 142);
}

#[test]
fn plot_torque_and_bad_flags() {
    let out = std::env::temp_dir().join(format!("linkage-torque-{}.svg", std::process::id()));
    let plot = linkage(&[
        "plot",
        "torque",
        "--design",
        "paper-3",
        "--gait",
        GAIT,
        "--joint-limit",
        "40",
        "--servo-torque",
        "20",
        "--servo-speed",
        "500",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(plot.status.success(), "{}", String::from_utf8_lossy(&plot.stderr));
    assert!(std::fs::read_to_string(&out).unwrap().contains("servo 2"));
    std::fs::remove_file(&out).ok();
    // A picture has no JSON or CSV form: the flags are `torque`'s only.
    for flag in ["--json", "--csv"] {
        let o =
            linkage(&["plot", "torque", "--design", "paper-3", "--gait", GAIT, flag, "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(String::from_utf8_lossy(&o.stderr).contains(flag), "{flag}");
        assert!(!out.exists());
    }
    for bad in [
        vec!["--stall-torque", "10"],
        vec!["--mass", "-3"],
        vec!["--servo-speed", "nan"],
        vec!["--moment-cols", "time_s", "nope"],
    ] {
        let o = linkage(&[&["torque", "--design", "paper-2", "--gait", GAIT][..], &bad[..]].concat());
        let code = o.status.code();
        assert!(code == Some(2) || (bad[0] == "--moment-cols" && code == Some(1)), "{bad:?}: {code:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(bad[0].trim_start_matches("--").split('-').next().unwrap()) || err.contains("nope"),
            "{bad:?}: {err}"
        );
    }
}

/// The numbers a designer sizes servos with do not depend on the command: at the humanoid example's optimum,
/// `linkage torque` (same design, gait and mass) gives the peak servo torque `linkage optimize` minimised,
/// both reading the gait by the file's [anatomy].
#[test]
fn torque_at_the_optimum_is_the_optimize_objective() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/designs/humanoid-optimize.toml")).unwrap();
    assert!(!text.contains("gait_angle_cols"), "the example's [anatomy] chooses the columns");
    // A short search: the point is the agreement at whatever optimum it finds.
    let text = text
        .replace("gait = \"../data/", &format!("gait = \"{root}/data/"))
        .replace("method = \"de\"", "method = \"de\"\npopulation = 16\nmax_generations = 4");
    let dir = std::env::temp_dir().join(format!("linkage-torque-opt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (problem, best) = (dir.join("problem.toml"), dir.join("best.toml"));
    std::fs::write(&problem, text).unwrap();
    let opt = linkage(&["optimize", "--linkage", problem.to_str().unwrap(), "--out", best.to_str().unwrap(), "--json"]);
    assert!(opt.status.success(), "{}", String::from_utf8_lossy(&opt.stderr));
    let o: serde_json::Value = serde_json::from_slice(&opt.stdout).unwrap();
    assert_eq!(o["feasible"], true);
    let objective = o["objective"].as_f64().unwrap();
    let t = linkage(&["torque", "--linkage", best.to_str().unwrap(), "--gait", GAIT, "--mass", "40", "--json"]);
    assert_eq!(t.status.code(), Some(0), "{}", String::from_utf8_lossy(&t.stderr));
    let r: serde_json::Value = serde_json::from_slice(&t.stdout).unwrap();
    let peak = (0..2).map(|k| r["servos"][k]["peak_torque_nm"].as_f64().unwrap()).fold(0.0, f64::max);
    assert!((peak - objective).abs() <= 1e-9 * objective, "torque {peak} vs optimize {objective}");
    // Read with the columns the example once named by hand (+dorsiflexion as +pitch), the loads differ: the
    // mapping is what decides them.
    let by_hand = linkage(&[
        "torque",
        "--linkage",
        best.to_str().unwrap(),
        "--gait",
        GAIT,
        "--mass",
        "40",
        "--angle-cols",
        "ankle_dorsiflexion_r_deg",
        "subtalar_inversion_r_deg",
        "--moment-cols",
        "ankle_dorsiflexion_r_moment_nm",
        "subtalar_inversion_r_moment_nm",
        "--json",
    ]);
    assert!(String::from_utf8_lossy(&by_hand.stderr).contains("override [anatomy]"));
    let h: serde_json::Value = serde_json::from_slice(&by_hand.stdout).unwrap();
    let other = (0..2).map(|k| h["servos"][k]["peak_torque_nm"].as_f64().unwrap()).fold(0.0, f64::max);
    assert!((other - peak).abs() > 0.01 * peak, "{other} vs {peak}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A servo's travel holds along a gait: with servo 1's range cut short, `linkage gait` counts the samples
/// beyond it and `linkage torque` lists the same samples, and says no.
#[test]
fn samples_beyond_a_servos_travel_are_reported() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/designs/humanoid-example.toml")).unwrap();
    let text = text.replacen("servo_sign = 1\n", "servo_sign = 1\nservo_range_deg = [-10, 10]\n", 1);
    let path = std::env::temp_dir().join(format!("linkage-travel-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let g = linkage(&["gait", "--linkage", p, "--file", GAIT, "--json", "--no-fit"]);
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    let g: serde_json::Value = serde_json::from_slice(&g.stdout).unwrap();
    let beyond: Vec<u64> = g["samples"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, s)| s["beyond_servo"] == true)
        .map(|(i, s)| {
            assert_eq!(s["inside"], false);
            // Servo 1's firmware angle is outside [-10, 10] degrees there.
            assert!(s["alpha1_deg"].as_f64().unwrap().abs() > 10.0 - 1e-6, "{s}");
            i as u64
        })
        .collect();
    assert!(!beyond.is_empty());
    assert_eq!(g["summary"]["n_beyond_servo"].as_u64().unwrap() as usize, beyond.len());
    let t = linkage(&["torque", "--linkage", p, "--gait", GAIT, "--mass", "40", "--json"]);
    assert_eq!(t.status.code(), Some(1), "beyond a servo's travel is a no");
    let t: serde_json::Value = serde_json::from_slice(&t.stdout).unwrap();
    let listed: Vec<u64> = t["beyond_servo"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(listed, beyond);
    std::fs::remove_file(&path).ok();
}
