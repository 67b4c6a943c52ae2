//! `linkage import mjcf` through the built binary: the design file on stdout or in --out (what every command
//! then takes), the warnings on stderr, and bad models or arguments as usage errors (exit 2) naming the element.

use std::path::{Path, PathBuf};

use crate::{linkage, text};

fn model(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mjcf").join(name).display().to_string()
}

fn scratch(name: &str) -> PathBuf {
    crate::scratch_in("import", name)
}

#[test]
fn the_design_file_goes_to_stdout_or_out_and_every_command_takes_it() {
    let out = linkage(&["import", "mjcf", &model("right_ankle.xml"), "--joints", "ankle_pitch,ankle_roll"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(out.stderr.is_empty(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let file = linkage_core::DesignFile::from_toml_str(&stdout).unwrap();
    assert_eq!(file.units, "m");
    assert_eq!(file.chain[0].servo_name.as_deref(), Some("servo_upper"));
    let lib = linkage_core::apps::mjcf_import::import_path(
        Path::new(&model("right_ankle.xml")),
        ["ankle_pitch", "ankle_roll"],
    );
    assert_eq!(file, lib.unwrap().file, "the CLI writes what the library reads");
    let path = scratch("ankle.toml");
    let p = path.display().to_string();
    let out =
        linkage(&["import", "mjcf", &model("right_ankle.xml"), "--joints", "ankle_pitch, ankle_roll", "--out", &p]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty() && text(&out.stderr).contains("wrote"));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), stdout);
    // The workspace is the foot hinges' box, at most a degree a step.
    let w = linkage(&["workspace", "--linkage", &p, "--json"]);
    assert!(w.status.success(), "{}", text(&w.stderr));
    let w: serde_json::Value = serde_json::from_slice(&w.stdout).unwrap();
    assert_eq!(w["settings"]["q1_deg"], serde_json::json!([-40.0, 25.0]));
    assert_eq!(w["n_total"], 66 * 41);
    let ik = linkage(&["ik", "--linkage", &p, "--phi1", "10", "--phi2", "-5", "--json"]);
    assert!(ik.status.success(), "{}", text(&ik.stderr));
    // JSON when the name says so.
    let j = scratch("ankle.json").display().to_string();
    let out =
        linkage(&["import", "mjcf", &model("right_ankle.xml"), "--joints", "ankle_pitch,ankle_roll", "--out", &j]);
    assert!(out.status.success());
    assert_eq!(linkage_core::DesignFile::from_path(Path::new(&j)).unwrap(), file);
}

#[test]
fn a_loop_open_at_qpos0_warns_on_stderr() {
    let out = linkage(&["import", "mjcf", &model("open_sites.xml"), "--joints", "pitch,roll"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.starts_with("warning: <connect name=\"loop_a\"> (open_sites.xml:") && err.contains("not closed"),
        "{err}"
    );
}

#[test]
fn bad_models_and_arguments_exit_2_naming_the_element() {
    let cases: [(&[&str], &str); 6] = [
        (&["right_ankle.xml", "--joints", "ankle_pitch,yaw"], "no joint is named \"yaw\""),
        (&["right_ankle.xml", "--joints", "rod1_ball,ankle_roll"], "<joint name=\"rod1_ball\"> (right_ankle.xml:"),
        (&["right_ankle.xml", "--joints", "ankle_pitch"], "is not two joint names"),
        (&["no_such.xml", "--joints", "a,b"], "no_such.xml"),
        (&["offset_sites.xml", "--joints", "pitch,servo_a"], "does not move with"),
        (&["right_ankle.xml"], "--joints"),
    ];
    for (args, says) in cases {
        let mut full = vec!["import", "mjcf"];
        let m = model(args[0]);
        full.push(&m);
        full.extend_from_slice(&args[1..]);
        let out = linkage(&full);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out.stderr));
        assert!(text(&out.stderr).contains(says), "{args:?}: {}", text(&out.stderr));
        assert!(out.stdout.is_empty());
    }
    // Malformed XML: roxmltree's position.
    let bad = scratch("bad.xml");
    std::fs::write(&bad, "<mujoco>\n  <worldbody>\n</mujoco>\n").unwrap();
    let out = linkage(&["import", "mjcf", &bad.display().to_string(), "--joints", "a,b"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("malformed XML in bad.xml") && err.contains("3:"), "{err}");
}

/// A linear design's export imports back as linear chains: `ik` then gives each slide's qpos in mm (the exported
/// qpos is the length, so the original's position plus its `position_zero`). A slide without a range, or off its
/// actuator's line, is a usage error (exit 2) naming the slide and the value.
#[test]
fn linear_actuators_import_and_bad_slides_exit_2() {
    let design = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/linear-example.toml").display().to_string();
    let export = linkage(&["export", "mjcf", "--linkage", &design]);
    assert!(export.status.success(), "{}", text(&export.stderr));
    let xml = text(&export.stdout);
    let model = scratch("linear.xml");
    std::fs::write(&model, &xml).unwrap();
    let toml = scratch("linear.toml").display().to_string();
    let out = linkage(&["import", "mjcf", &model.display().to_string(), "--joints", "pitch,roll", "--out", &toml]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let ik = |file: &str| {
        let out = linkage(&["ik", "--linkage", file, "--phi1", "10", "--phi2", "-5", "--json"]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        [crate::f(&v["alpha1_mm"]), crate::f(&v["alpha2_mm"])]
    };
    let (back, original) = (ik(&toml), ik(&design));
    for k in 0..2 {
        assert!((back[k] - (original[k] + 215.0)).abs() < 1e-9, "{back:?} {original:?}");
    }
    let slide = "<joint name=\"left_actuator\" type=\"slide\"";
    let line = xml.lines().find(|l| l.contains(slide)).unwrap();
    let no_range = line.replace(" range=\"0.215 0.3\"", "");
    let off_line = line.replace("axis=\"-0.030992856001527454 0 -0.9995196060492604\"", "axis=\"0 0 -1\"");
    assert!(no_range != line && off_line != line, "{line}");
    let cases = [
        (
            xml.replace(line, &no_range).replace(" ctrllimited=\"true\" ctrlrange=\"0.215 0.3\"", ""),
            ["has no range", "a linear actuator's stroke"],
        ),
        (xml.replace(line, &off_line), ["1.77604", "degrees off the line"]),
    ];
    for (bad, says) in cases {
        let path = scratch("bad_slide.xml");
        std::fs::write(&path, bad).unwrap();
        let out = linkage(&["import", "mjcf", &path.display().to_string(), "--joints", "pitch,roll"]);
        assert_eq!(out.status.code(), Some(2), "{says:?}: {}", text(&out.stderr));
        let err = text(&out.stderr);
        assert!(err.contains("<joint name=\"left_actuator\"> (bad_slide.xml:"), "{err}");
        assert!(says.iter().all(|s| err.contains(s)), "{says:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}
