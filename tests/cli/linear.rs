//! Linear-actuator chains through the command line: a linear design's IK and FK in mm, the keys of the
//! other kind and bad strokes refused naming the key, and the MuJoCo export (gait and actuator sizing:
//! tests/cli/linear_loads.rs).

use serde_json::Value;

use crate::{f, linkage, temp_file, text};

const LINEAR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/linear-example.toml");

fn json(args: &[&str]) -> Value {
    let out = linkage(args);
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The IK gives positions in mm (`alpha1_mm`): the length less `position_zero`, as the file says; FK from
/// those positions gives the pose back.
#[test]
fn ik_and_fk_speak_millimetres_and_round_trip() {
    let ik = json(&["ik", "--linkage", LINEAR, "--pitch", "10", "--roll", "5", "--json"]);
    assert!(ik.get("alpha1_deg").is_none(), "{ik}");
    let (a1, a2) = (f(&ik["alpha1_mm"]), f(&ik["alpha2_mm"]));
    // Independently: the distance from the base joint to the foot joint turned by the pose, less 215 mm.
    let (p, r) = (10f64.to_radians(), 5f64.to_radians());
    let foot = |y: f64| {
        // Roll about x through (0, 0, -18), then pitch about y through the origin.
        let (x, z) = (-50.0, -28.0 + 18.0);
        let (y1, z1) = (y * r.cos() - z * r.sin(), y * r.sin() + z * r.cos() - 18.0);
        [x * p.cos() + z1 * p.sin(), y1, -x * p.sin() + z1 * p.cos()]
    };
    for (a, y) in [(a1, 30.0), (a2, -30.0)] {
        let x = foot(y);
        let length = ((-42.0 - x[0]).powi(2) + (y - x[1]).powi(2) + (230.0 - x[2]).powi(2)).sqrt();
        assert!((a - (length - 215.0)).abs() < 1e-9, "{a} vs {}", length - 215.0);
    }
    let (s1, s2) = (format!("{a1}"), format!("{a2}"));
    let fk = json(&["fk", "--linkage", LINEAR, "--alpha1", &s1, "--alpha2", &s2, "--json"]);
    assert!((f(&fk["pitch_deg"]) - 10.0).abs() < 1e-9 && (f(&fk["roll_deg"]) - 5.0).abs() < 1e-9, "{fk}");
    assert_eq!(f(&fk["alpha1_mm"]), a1);
    let exact = json(&["fk", "--linkage", LINEAR, "--alpha1", &s1, "--alpha2", &s2, "--method", "exact", "--json"]);
    assert!((f(&exact["pitch_deg"]) - 10.0).abs() < 1e-9, "{exact}");
    let text_out = text(&linkage(&["ik", "--linkage", LINEAR, "--pitch", "10", "--roll", "5"]).stdout);
    assert!(text_out.contains(" mm, alpha2 = "), "{text_out}");
}

/// A pose whose length is beyond the stroke is not valid, and says which actuator and its stroke.
#[test]
fn a_pose_beyond_the_stroke_is_not_valid() {
    let text_in = std::fs::read_to_string(LINEAR).unwrap().replace("stroke = [215, 300]", "stroke = [255, 262]");
    let path = temp_file("linear-narrow.toml", &text_in);
    let out = linkage(&["ik", "--linkage", path.to_str().unwrap(), "--pitch", "20", "--roll", "0"]);
    let out = text(&out.stdout);
    assert!(out.contains("outside its stroke [255, 262] mm"), "{out}");
    let w = json(&["workspace", "--linkage", path.to_str().unwrap(), "--json"]);
    let wide = json(&["workspace", "--linkage", LINEAR, "--json"]);
    assert!(f(&w["n_beyond_servo"]) > 0.0 && f(&w["n_valid"]) < f(&wide["n_valid"]), "{w}");
}

/// Bad linear chains are usage errors (exit 2) naming the key.
#[test]
fn bad_linear_chains_are_usage_errors_naming_the_key() {
    let good = std::fs::read_to_string(LINEAR).unwrap();
    let crank = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-2.toml")).unwrap();
    let cases = [
        ("stroke lo = hi", good.replacen("stroke = [215, 300]", "stroke = [250, 250]", 1), "chain[1].stroke"),
        ("stroke lo > hi", good.replacen("stroke = [215, 300]", "stroke = [300, 215]", 1), "chain[1].stroke"),
        ("stroke lo <= 0", good.replacen("stroke = [215, 300]", "stroke = [0, 300]", 1), "chain[1].stroke"),
        ("no stroke", good.replacen("stroke = [215, 300]", "", 1), "chain[1].stroke: is missing"),
        (
            "base on foot joint",
            good.replacen("base_joint = [-42, 30, 230]", "base_joint = [-50, 30, -28]", 1),
            "chain[1].base_joint: must not coincide",
        ),
        (
            "crank key in a linear chain",
            good.replacen("kind = \"linear\"", "kind = \"linear\"\naxis = [0, 1, 0]", 1),
            "chain[1].axis: is not a key of a linear chain",
        ),
        (
            // The crank's defaults written out are still a crank's keys.
            "servo_sign = 1 in a linear chain",
            good.replacen("kind = \"linear\"", "kind = \"linear\"\nservo_sign = 1", 1),
            "chain[1].servo_sign: is not a key of a linear chain",
        ),
        (
            "servo_zero_deg = 0 in a linear chain",
            good.replacen("kind = \"linear\"", "kind = \"linear\"\nservo_zero_deg = 0", 1),
            "chain[1].servo_zero_deg: is not a key of a linear chain",
        ),
        (
            "linear key in a crank chain",
            crank.replacen("rod = 62.0", "rod = 62.0\nstroke = [50, 70]", 1),
            "chain[1].stroke: is not a key of a crank chain",
        ),
        (
            "bad sign",
            good.replacen("position_zero = 215", "position_zero = 215\nposition_sign = 2", 1),
            "position_sign",
        ),
        ("unknown kind", good.replacen("kind = \"linear\"", "kind = \"hydraulic\"", 1), "hydraulic"),
    ];
    for (what, body, want) in cases {
        let path = temp_file(&format!("linear-bad-{}.toml", what.replace([' ', '=', '<', '>'], "-")), &body);
        let out = linkage(&["workspace", "--linkage", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{what}: {}", text(&out.stderr));
        let err = text(&out.stderr);
        assert!(err.contains(want), "{what}: {err}");
    }
}

/// `export mjcf` writes a linear design: each actuator a slide (qpos its length, m) with a position actuator
/// whose stiffness `--linear-kp` sets (N/m), limited to the stroke; a `--linear-kp` of 0 is a usage error.
#[test]
fn export_mjcf_writes_slides_for_linear_actuators() {
    let out = linkage(&["export", "mjcf", "--linkage", LINEAR, "--linear-kp", "25000"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let xml = text(&out.stdout);
    for part in [
        "<body name=\"cyl1\"",
        "name=\"cyl1_ball\"",
        "<joint name=\"left_actuator\" type=\"slide\"",
        "<position name=\"right_actuator\" joint=\"right_actuator\" kp=\"25000\" ctrllimited=\"true\" ctrlrange=\"0.215 0.3\"/>",
        "<connect name=\"close2\" body1=\"rod2\" body2=\"foot\"",
    ] {
        assert!(xml.contains(part), "{part} not in the model:\n{xml}");
    }
    let hinges = linkage(&["export", "mjcf", "--linkage", LINEAR, "--rod-joints", "hinges"]);
    assert!(hinges.status.success(), "{}", text(&hinges.stderr));
    let xml = text(&hinges.stdout);
    assert!(xml.contains("name=\"cyl1_u1\"") && xml.contains("name=\"cyl2_u2\"") && !xml.contains("ball"), "{xml}");
    let bad = linkage(&["export", "mjcf", "--linkage", LINEAR, "--linear-kp", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad.stderr).contains("--linear-kp"), "{}", text(&bad.stderr));
}
