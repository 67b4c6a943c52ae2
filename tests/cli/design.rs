//! Design files through the built binary: every command takes `--linkage`, the paper's files give the
//! presets' numbers, `design` writes and mirrors files, and bad files are usage errors naming the key.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::linkage;

fn design(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("designs").join(name).display().to_string()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn scratch(name: &str) -> PathBuf {
    crate::scratch_in("design", name)
}

/// The paper's files give what the preset flags give, in every command.
#[test]
fn paper_files_equal_the_presets() {
    let file = design("paper-2.toml");
    for args in [
        vec!["workspace", "--json"],
        vec!["ik", "--phi1", "5", "--phi2", "-10", "--json"],
        vec!["fk", "--alpha1", "10", "--alpha2", "-5", "--json"],
        vec!["fk", "--alpha1", "10", "--alpha2", "-5", "--method", "exact", "--json"],
    ] {
        let mut a = json(&linkage(&[args.clone(), vec!["--design", "paper-2"]].concat()));
        let mut b = json(&linkage(&[args.clone(), vec!["--linkage", &file]].concat()));
        a.as_object_mut().unwrap().remove("design");
        b.as_object_mut().unwrap().remove("design");
        assert_eq!(a, b, "{args:?}");
    }
}

#[test]
fn every_command_takes_a_design_file() {
    let h = design("humanoid-example.toml");
    let w = json(&linkage(&["workspace", "--linkage", &h, "--json"]));
    assert_eq!(w["settings"]["q1_deg"], serde_json::json!([-40.0, 25.0]));
    assert_eq!(w["n_total"], 131 * 81);
    assert!(w["w"].as_f64().unwrap() > 0.5);
    // The pose and servo angles under the file's names and firmware convention, and back through fk.
    let ik = json(&linkage(&["ik", "--linkage", &h, "--q1", "-20", "--q2", "10", "--json"]));
    assert_eq!((ik["pitch_deg"].as_f64(), ik["roll_deg"].as_f64()), (Some(-20.0), Some(10.0)));
    let (a1, a2) = (ik["alpha1_deg"].as_f64().unwrap(), ik["alpha2_deg"].as_f64().unwrap());
    let (a1s, a2s) = (a1.to_string(), a2.to_string());
    let start = ["--start-q1", "-19", "--start-q2", "9"];
    let fk =
        json(&linkage(&[&["fk", "--linkage", &h, "--alpha1", &a1s, "--alpha2", &a2s, "--json"], &start[..]].concat()));
    assert!(
        (fk["pitch_deg"].as_f64().unwrap() + 20.0).abs() < 1e-9
            && (fk["roll_deg"].as_f64().unwrap() - 10.0).abs() < 1e-9
    );
    // The second servo's sign is -1: its firmware angle is minus the model's (which `design` reports at zero).
    let lo = json(&linkage(&[
        "workspace",
        "--linkage",
        &h,
        "--q1-range",
        "-10:5",
        "--q2-range",
        "-3:3",
        "--step",
        "1",
        "--joint-limit",
        "none",
        "--json",
    ]));
    assert_eq!((lo["n_total"].as_u64(), lo["settings"]["joint_limit_deg"].as_str()), (Some(16 * 7), Some("none")));
    for args in [
        vec!["fit", "--linkage", &h, "--degree", "3", "--json"],
        vec!["solvers", "--linkage", &h, "--range", "10", "--step", "2", "--json"],
        vec!["gait", "--linkage", &h, "--file", "data/gait/ankle_angles_falisse2019_subject1.csv", "--json"],
        vec!["design", "--linkage", &h, "--json"],
    ] {
        let out = linkage(&args);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let png = scratch("h.png");
    let out = linkage(&["plot", "workspace", "--linkage", &h, "--out", png.to_str().unwrap()]);
    assert!(out.status.success() && png.exists(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// `design --out` writes a file every command reads back to the same numbers; `--mirror` of a mirrored file
/// gives the original's numbers; a file that cannot be written leaves nothing behind.
#[test]
fn design_writes_and_mirrors_files() {
    let out_file = scratch("paper-3.toml");
    let out = linkage(&["design", "--design", "paper-3", "--out", out_file.to_str().unwrap()]);
    assert!(out.status.success());
    let from_file = json(&linkage(&["workspace", "--linkage", out_file.to_str().unwrap(), "--json"]));
    let preset = json(&linkage(&["workspace", "--design", "paper-3", "--json"]));
    assert_eq!(
        (from_file["n_valid"].clone(), from_file["eta"].clone()),
        (preset["n_valid"].clone(), preset["eta"].clone())
    );

    let h = design("humanoid-example.toml");
    let right = scratch("right.json");
    assert!(linkage(&["design", "--linkage", &h, "--mirror", "y", "--out", right.to_str().unwrap()]).status.success());
    let l = json(&linkage(&["ik", "--linkage", &h, "--q1", "-12", "--q2", "7", "--json"]));
    let r = json(&linkage(&["ik", "--linkage", right.to_str().unwrap(), "--q1", "-12", "--q2", "7", "--json"]));
    for k in ["alpha1_deg", "alpha2_deg", "max_joint_angle_deg"] {
        assert!((l[k].as_f64().unwrap() - r[k].as_f64().unwrap()).abs() < 1e-9, "{k}: {l} {r}");
    }
    let bad = linkage(&["design", "--design", "paper-2", "--out", "/no/such/dir/f.toml"]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/no/such/dir/f.toml"));
    let zero = linkage(&["design", "--design", "paper-2", "--mirror", "0,0,0"]);
    assert_eq!(zero.status.code(), Some(2));
}

#[test]
fn bad_design_files_are_usage_errors_naming_the_key() {
    let good = std::fs::read_to_string(design("paper-2.toml")).unwrap();
    let second = good.rfind("[[chain]]").unwrap();
    let cases = [
        (
            "missing chain",
            good[..second].to_string() + "\n[limits]\njoint_deg = 21.0\n",
            "exactly two [[chain]] tables (found 1)",
        ),
        (
            "three chains",
            good.replace("[limits]", &format!("{}[limits]", &good[second..good.find("[limits]").unwrap()])),
            "found 3",
        ),
        ("unknown key", good.replace("units = \"mm\"", "units = \"mm\"\nwheels = 4"), "unknown field `wheels`"),
        (
            "parallel axes",
            good.replace("axis2 = [0.0, 0.0, 1.0]", "axis2 = [0.0, -3.0, 0.0]"),
            "joint.axis2: must not be parallel",
        ),
        ("NaN", good.replacen("rod = 62.0", "rod = nan", 1), "chain[1].rod"),
        ("rod cannot reach", good.replacen("rod = 62.0", "rod = 400.0", 1), "chain[1]: does not assemble"),
        ("inch", good.replace("units = \"mm\"", "units = \"inch\""), "units: must be \"mm\" or \"m\""),
        ("bad TOML", "[[chain]\n".to_string(), "design file"),
    ];
    for (what, text, want) in cases {
        let path = scratch(&format!("bad-{}.toml", what.replace(' ', "-")));
        std::fs::write(&path, text).unwrap();
        let out = linkage(&["workspace", "--linkage", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{what}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want) && err.contains("--linkage"), "{what}: {err}");
    }
    let out = linkage(&["workspace", "--linkage", "/no/such/design.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/design.toml"));
    let both = linkage(&["workspace", "--linkage", &design("paper-2.toml"), "--design", "paper-1"]);
    assert_eq!(both.status.code(), Some(2));
}

/// `export mjcf` writes the model (stdout or `--out`, whole), for a preset or a file; bad options are usage
/// errors; an unwritable `--out` is a failure that leaves nothing behind.
#[test]
fn export_mjcf_writes_a_model() {
    let out = linkage(&["export", "mjcf", "--design", "paper-2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let xml = String::from_utf8_lossy(&out.stdout);
    for part in [
        "<mujoco model=\"paper solution 2\">",
        "name=\"phi1\"",
        "name=\"servo2\"",
        "<connect name=\"close1\"",
        "</mujoco>",
    ] {
        assert!(xml.contains(part), "{part} not in the model");
    }
    let file = scratch("ankle.xml");
    let h = design("humanoid-example.toml");
    let out = linkage(&["export", "mjcf", "--linkage", &h, "--out", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("name=\"pitch\"") && text.contains("name=\"roll\"") && text.ends_with("</mujoco>\n"));
    assert_eq!(linkage(&["export", "mjcf", "--design", "paper-2", "--crank-mass", "-1"]).status.code(), Some(2));
    // Below what MuJoCo loads: a usage error naming the flag and the least value.
    for (flag, value, least) in [("--radius", "1e-5", "0.0001 m"), ("--rod-mass", "1e-12", "1e-6 kg")] {
        let out = linkage(&["export", "mjcf", "--design", "paper-2", flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag) && err.contains(least), "{flag} {value}: {err}");
    }
    // The rods' crank-side joints: a ball (default) or two hinges.
    let hinges = linkage(&["export", "mjcf", "--design", "paper-2", "--rod-joints", "hinges"]);
    assert!(hinges.status.success(), "{}", String::from_utf8_lossy(&hinges.stderr));
    let text = String::from_utf8_lossy(&hinges.stdout);
    assert!(text.contains("name=\"rod1_u1\"") && text.contains("name=\"rod2_u2\"") && !text.contains("ball"));
    assert!(xml.contains("name=\"rod1_ball\"") && !xml.contains("rod1_u1"));
    // A name XML cannot hold (a NUL, from the file's `name`): refused, naming the key.
    let nul = scratch("nul-name.toml");
    let text = std::fs::read_to_string(design("paper-2.toml")).unwrap();
    let text = text.lines().filter(|l| !l.starts_with("name =")).collect::<Vec<_>>().join("\n");
    std::fs::write(&nul, format!("name = \"a\\u0000b\"\n{text}\n")).unwrap();
    let out = linkage(&["export", "mjcf", "--linkage", nul.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("name") && err.contains("\\0"), "{err}");
    let bad = linkage(&["export", "mjcf", "--design", "paper-2", "--rod-joints", "universal"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--rod-joints"));
    let dir = scratch("no-such-dir");
    let target = dir.join("ankle.xml");
    let bad = linkage(&["export", "mjcf", "--design", "paper-2", "--out", target.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(!target.exists());
}

/// `optimize --linkage` solves a file's [optimize] problem and writes the optimum as a file `workspace` reads.
#[test]
fn optimize_a_design_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("designs/humanoid-optimize.toml")).unwrap();
    let gait = root.join("data/gait").display().to_string();
    let text =
        text.replace("../data/gait", &gait).replace("seed = 1", "seed = 1\npopulation = 24\nmax_generations = 8");
    let problem = scratch("problem.toml");
    std::fs::write(&problem, text).unwrap();
    let best = scratch("best.toml");
    let out = linkage(&["optimize", "--linkage", problem.to_str().unwrap(), "--out", best.to_str().unwrap(), "--json"]);
    let r = json(&out);
    assert_eq!(r["feasible"], true);
    assert_eq!(r["parameters"].as_object().unwrap().len(), 8);
    let w = json(&linkage(&["workspace", "--linkage", best.to_str().unwrap(), "--json"]));
    assert!((w["w"].as_f64().unwrap() - r["evaluation"]["w"].as_f64().unwrap()).abs() < 1e-12);
    let none = linkage(&["optimize", "--linkage", &design("paper-2.toml")]);
    assert_eq!(none.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&none.stderr).contains("[optimize]"));
}
