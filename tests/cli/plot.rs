//! `linkage plot` through the built binary: the files exist, decode, have the requested size, and show
//! what they should where it can be checked from the pixels.

use std::path::PathBuf;
use std::process::Command;

use crate::{linkage, ANKLE, HIP};

fn out_path(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn run_ok(args: &[&str]) {
    let out = linkage(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn count_colour(img: &image::RgbImage, rgb: [u8; 3]) -> usize {
    img.pixels().filter(|p| p.0 == rgb).count()
}

#[test]
fn workspace_png_has_the_requested_size_and_shows_regions_and_outside_samples() {
    let p = out_path("ws.png");
    run_ok(&[
        "plot",
        "workspace",
        "--design",
        "paper-2",
        "--gait",
        ANKLE,
        "--out",
        p.to_str().unwrap(),
        "--width",
        "640",
        "--height",
        "480",
    ]);
    let img = image::open(&p).expect("decodable PNG").to_rgb8();
    assert_eq!(img.dimensions(), (640, 480));
    // Valid (blue) and real-only (light blue) cells are drawn, and outside samples (red) are marked: the
    // main ankle gait leaves the workspace of solution 2 (`linkage gait` counts 17 samples outside).
    assert!(count_colour(&img, [49, 130, 189]) > 1000);
    assert!(count_colour(&img, [198, 219, 239]) > 1000);

    let red_with_outside = count_colour(&img, [215, 25, 28]);

    // A gait entirely inside: only the legend's cross is red.
    let inside = out_path("inside_gait.csv");
    std::fs::write(
        &inside,
        "percent_gait_cycle,ankle_dorsiflexion_r_deg,subtalar_inversion_r_deg\n0,0,0\n50,3,1\n100,-2,-1\n",
    )
    .unwrap();
    let q = out_path("ws_inside.png");
    run_ok(&[
        "plot",
        "workspace",
        "--design",
        "paper-2",
        "--gait",
        inside.to_str().unwrap(),
        "--out",
        q.to_str().unwrap(),
        "--width",
        "640",
        "--height",
        "480",
    ]);
    let img = image::open(&q).unwrap().to_rgb8();
    let red_legend = count_colour(&img, [215, 25, 28]);
    assert!(red_legend > 0 && red_with_outside > red_legend + 17 * 10, "{red_with_outside} vs {red_legend}");

    // Without a gait there is nothing red.
    let q = out_path("ws_nogait.png");
    run_ok(&["plot", "workspace", "--design", "paper-2", "--out", q.to_str().unwrap()]);
    let img = image::open(&q).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (900, 700));
    assert_eq!(count_colour(&img, [215, 25, 28]), 0);
}

/// Poses beyond a servo's travel have their own colour and legend entry; without servo travel neither shows.
#[test]
fn workspace_plot_shows_poses_beyond_servo_travel() {
    let paper = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-2.toml")).unwrap();
    let file = out_path("servo-travel.toml");
    std::fs::write(&file, paper.replacen("rod = 62.0", "rod = 62.0\nservo_range_deg = [-10.0, 12.5]", 1)).unwrap();
    let (held, free) = (out_path("held.svg"), out_path("free.svg"));
    run_ok(&["plot", "workspace", "--linkage", file.to_str().unwrap(), "--out", held.to_str().unwrap()]);
    run_ok(&["plot", "workspace", "--design", "paper-2", "--out", free.to_str().unwrap()]);
    let (held, free) = (std::fs::read_to_string(&held).unwrap(), std::fs::read_to_string(&free).unwrap());
    let orange = "#FDD0A2";
    assert!(held.matches(orange).count() > 20 && held.contains("beyond servo travel"));
    assert!(!free.contains(orange) && !free.contains("beyond servo travel"));
}

#[test]
fn svg_output_is_an_svg_of_the_requested_size() {
    let p = out_path("ws.svg");
    run_ok(&[
        "plot",
        "workspace",
        "--a",
        "60",
        "--c",
        "3",
        "--l2",
        "62",
        "--gait",
        ANKLE,
        "--gait",
        HIP,
        "--range",
        "30",
        "--out",
        p.to_str().unwrap(),
        "--width",
        "700",
        "--height",
        "650",
    ]);
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.trim_start().starts_with("<svg"), "{}", &text[..80.min(text.len())]);
    let head = &text[..text.find('>').unwrap()];
    assert!(head.contains("width=\"700\"") && head.contains("height=\"650\""), "{head}");
    assert!(text.trim_end().ends_with("</svg>"));
    assert!(text.contains("hip gait") && text.contains("ankle gait") && text.contains("W = "));
}

/// `--fit` draws the gait moved by the offset `linkage gait` reports.
#[test]
fn fit_overlay_uses_the_gait_commands_offset() {
    let p = out_path("fit.svg");
    run_ok(&["plot", "workspace", "--design", "paper-2", "--gait", ANKLE, "--fit", "--out", p.to_str().unwrap()]);
    let text = std::fs::read_to_string(&p).unwrap();
    let out = linkage(&["gait", "--design", "paper-2", "--file", ANKLE, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (d1, d2) = (v["fit"]["offset"]["phi1_deg"].as_f64().unwrap(), v["fit"]["offset"]["phi2_deg"].as_f64().unwrap());
    let label = format!("moved by ({d1:+.2}°, {d2:+.2}°)");
    assert!(text.contains(&label), "{label} not in the SVG");
    let out = linkage(&["plot", "workspace", "--design", "paper-2", "--fit"]);
    assert_eq!(out.status.code(), Some(2), "--fit needs --gait");
}

#[test]
fn real_and_lambda_maps_are_drawn() {
    let p = out_path("real.png");
    run_ok(&["plot", "real", "--design", "paper-fig4", "--out", p.to_str().unwrap()]);
    let img = image::open(&p).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (900, 700));
    // Fig. 4 prototype: the det Jx = 0 curves (orange) lie inside the real region of [-90, 90] deg.
    assert!(count_colour(&img, [230, 85, 13]) > 100);

    let p = out_path("lambda.png");
    run_ok(&[
        "plot",
        "lambda",
        "--design",
        "paper-3",
        "--gait",
        ANKLE,
        "--out",
        p.to_str().unwrap(),
        "--width",
        "1000",
        "--height",
        "700",
    ]);
    let img = image::open(&p).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1000, 700));
    let p = out_path("lambda.svg");
    run_ok(&["plot", "lambda", "--design", "paper-3", "--lambda-max", "1.2", "--out", p.to_str().unwrap()]);
    assert!(std::fs::read_to_string(&p).unwrap().contains("λ ≥ 1.200"));
}

#[test]
fn bad_outputs_and_flags_are_errors() {
    let out = linkage(&["plot", "workspace", "--design", "paper-2", "--out", "/tmp/ws.jpg"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains(".png or .svg"));
    // A missing folder is the user's argument: a usage error, found before any work.
    let out = linkage(&["plot", "workspace", "--design", "paper-2", "--out", "/nonexistent/dir/ws.png"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("error: --out /nonexistent/dir/ws.png"));
    let out = linkage(&["plot", "workspace", "--design", "paper-2", "--width", "10"]);
    assert_eq!(out.status.code(), Some(2), "a bad flag value is a usage error");
    let bad = out_path("bad_gait.csv");
    std::fs::write(&bad, "percent_gait_cycle,ankle_dorsiflexion_r_deg,subtalar_inversion_r_deg\n0,1,2\n1,x,2\n")
        .unwrap();
    let out = linkage(&[
        "plot",
        "workspace",
        "--design",
        "paper-2",
        "--gait",
        bad.to_str().unwrap(),
        "--out",
        out_path("never.png").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3") && err.contains("ankle_dorsiflexion_r_deg"), "{err}");
}

/// `plot pareto` reads the CSV of `linkage pareto --csv` by column name, skips infeasible rows, and marks
/// the paper's designs.
#[test]
fn pareto_from_csv() {
    let csv = out_path("front.csv");
    std::fs::write(
        &csv,
        "w_min,feasible,a,c,l2,w,eta,n_valid,evaluations\n\
         0.3,true,57.8,0,49.2,0.3001,0.6515,3061,4217\n\
         0.25,true,45,0,31,0.2502,0.5950,2552,100\n\
         0.45,false,,,,,,,900\n\
         0.34,true,60,3.0,62.0,0.3402,0.7044,3470,3426\n",
    )
    .unwrap();
    let svg = out_path("pareto.svg");
    run_ok(&["plot", "pareto", "--from", csv.to_str().unwrap(), "--out", svg.to_str().unwrap()]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("(3 optima)"), "the infeasible row is skipped");
    assert!(text.contains("A 60.0 C 3.0 L2 62.0") && text.contains("paper 2"));
    let png = out_path("pareto.png");
    run_ok(&[
        "plot",
        "pareto",
        "--from",
        csv.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
        "--width",
        "500",
        "--height",
        "400",
    ]);
    assert_eq!(image::open(&png).unwrap().to_rgb8().dimensions(), (500, 400));

    for (name, contents, needle) in [
        ("no_eta.csv", "w_min,feasible,a,c,l2,w\n0.3,true,1,2,3,0.3\n", "column eta: no such column"),
        ("bad_cell.csv", "w_min,feasible,a,c,l2,w,eta\n0.3,true,1,x,3,0.3,0.6\n", "line 2, column c"),
        ("none.csv", "w_min,feasible,a,c,l2,w,eta\n0.3,false,,,,,\n", "no feasible rows"),
    ] {
        let p = out_path(name);
        std::fs::write(&p, contents).unwrap();
        let out = linkage(&[
            "plot",
            "pareto",
            "--from",
            p.to_str().unwrap(),
            "--out",
            out_path("never.svg").to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(1), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{name}: {err}");
    }
}

/// Values outside what `linkage pareto` writes are refused naming the line and column; before, eta or
/// w_min of +-1e308 made the axis range infinite and the mesh loop forever, and a w_min outside [0, 1] was
/// drawn. Each run has a deadline, so a loop fails the test instead of hanging it.
#[test]
fn pareto_csv_out_of_range_values_are_refused_without_hanging() {
    use std::time::{Duration, Instant};
    let header = "w_min,feasible,a,c,l2,w,eta,n_valid,evaluations\n0.25,true,45,0,31,0.2502,0.5950,2552,100\n";
    for (i, (row, needle)) in [
        ("0.3,true,57.8,0,49.2,0.3001,1e308,3061,4217", "line 3, column eta: 1e308 is outside (0, 1000000]"),
        ("0.3,true,57.8,0,49.2,0.3001,-1e308,3061,4217", "line 3, column eta"),
        ("1e308,true,57.8,0,49.2,0.3001,0.65,3061,4217", "line 3, column w_min"),
        ("1.5,true,57.8,0,49.2,0.3001,0.65,3061,4217", "line 3, column w_min: 1.5 is outside [0, 1]"),
        ("-0.1,true,57.8,0,49.2,0.3001,0.65,3061,4217", "line 3, column w_min"),
        ("0.3,true,57.8,0,49.2,1e308,0.65,3061,4217", "line 3, column w"),
        ("0.3,true,57.8,0,1e308,0.3001,0.65,3061,4217", "line 3, column l2"),
    ]
    .into_iter()
    .enumerate()
    {
        let csv = out_path(&format!("overflow_{i}.csv"));
        std::fs::write(&csv, format!("{header}{row}\n")).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_linkage"))
            .args(["plot", "pareto", "--from", csv.to_str().unwrap(), "--out"])
            .arg(out_path(&format!("overflow_{i}.png")))
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if start.elapsed() > Duration::from_secs(20) {
                child.kill().unwrap();
                panic!("{row}: still running after 20 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{row}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{row}: {err}");
    }
}

/// `--help` of each plot says where the picture goes without `--out`.
#[test]
fn plot_help_states_the_default_output_file() {
    for (kind, file) in
        [("workspace", "workspace.png"), ("real", "real.png"), ("lambda", "lambda.png"), ("pareto", "pareto.png")]
    {
        let out = linkage(&["plot", kind, "--help"]);
        assert!(out.status.success());
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.contains("default: KIND.png in the current directory") && help.contains(file), "{kind}: {help}");
    }
}

/// `plot real`'s subtitle names its count the real share, not W (the workspace ratio everywhere else).
#[test]
fn real_plot_subtitle_says_real_share() {
    let svg = out_path("real_share.svg");
    run_ok(&["plot", "real", "--a", "60", "--c", "0", "--l2", "34", "--step", "5", "--out", svg.to_str().unwrap()]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("real share = "), "no 'real share = ' in the SVG");
    assert!(!text.contains(">W = "), "the real plot's subtitle still says W");
}

/// Pictures a user cannot get are usage errors, found before any work: a missing output folder, a grid finer
/// than any image; and a fit grid too fine to solve.
#[test]
fn impossible_outputs_and_grids_are_usage_errors() {
    for (args, says) in [
        (&["plot", "workspace", "--design", "paper-2", "--out", "/nonexistent/dir/w.png"][..], "does not exist"),
        (&["plot", "workspace", "--design", "paper-2", "--step", "0.002"][..], "finer than any picture"),
        (&["fit", "--design", "paper-2", "--range", "25", "--step", "0.001"][..], "--step 0.001"),
    ] {
        let out = linkage(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
