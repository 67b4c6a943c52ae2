//! `linkage optimize` and `linkage pareto` through the built binary: the optimum re-checked by
//! `linkage workspace` and `linkage gait` (independent routes), determinism, an impossible constraint,
//! usage errors, and the front's monotonicity. Coarse grid (1 deg) and few starts to stay fast.

use std::process::Command;

use serde_json::Value;

use crate::{f, linkage, ANKLE};

const FAST: &[&str] = &["--step", "1", "--starts", "2", "--max-evaluations", "150"];

fn run_json(args: &[&str]) -> Value {
    let out = linkage(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    // Stderr is not a terminal, so no progress; a gait read for a design without [anatomy] gets its one-line
    // notice, and nothing else.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines().all(|l| l.starts_with("note: the design declares no [anatomy]")) && err.lines().count() <= 1,
        "stderr is not a terminal, so no progress: {err}"
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn with_fast<'a>(args: &[&'a str]) -> Vec<&'a str> {
    args.iter().chain(FAST).copied().collect()
}

/// `linkage workspace` of a design on the same coarse grid.
fn workspace(a: f64, c: f64, l2: f64) -> Value {
    let (a, c, l2) = (a.to_string(), c.to_string(), l2.to_string());
    run_json(&["workspace", "--a", &a, "--c", &c, "--l2", &l2, "--step", "1", "--json"])
}

#[test]
fn optimum_is_feasible_by_linkage_workspace_and_reproducible() {
    let args = with_fast(&["optimize", "--w-min", "0.28", "--json"]);
    let r = run_json(&args);
    let best = &r["best"];
    assert_eq!(best["feasible"], true);
    let d = &best["design"];
    let (a, c, l2) = (f(&d["a"]), f(&d["c"]), f(&d["l2"]));
    assert!((40.0..=60.0).contains(&a) && (0.0..=20.0).contains(&c) && (30.0..=70.0).contains(&l2));
    let ws = workspace(a, c, l2);
    assert!(f(&ws["w"]) >= 0.28, "{ws}");
    assert_eq!(f(&ws["w"]), f(&best["w"]));
    assert_eq!(f(&ws["eta"]), f(&best["eta"]));
    assert_eq!(r["settings"]["w_min"], 0.28);
    assert_eq!(r["settings"]["seed"], 1);
    assert_eq!(r["settings"]["bounds_a"], serde_json::json!([40.0, 60.0]));
    assert!(r["evaluations"].as_u64().unwrap() > 10);
    // Same seed, same bytes.
    assert_eq!(linkage(&args).stdout, linkage(&args).stdout);
    // The paper's solution 1 is the first start.
    assert_eq!(r["starts"][0]["start"], serde_json::json!([60.0, 0.0, 34.0]));
}

#[test]
fn bounds_and_b_are_honoured() {
    let r = run_json(&with_fast(&[
        "optimize",
        "--w-min",
        "0.2",
        "--bounds-a",
        "50:55",
        "--bounds-c",
        "2:4",
        "--bounds-l2",
        "40:45",
        "--b",
        "60",
        "--json",
    ]));
    let d = &r["best"]["design"];
    let (a, c, l2) = (f(&d["a"]), f(&d["c"]), f(&d["l2"]));
    assert!((50.0..=55.0).contains(&a) && (2.0..=4.0).contains(&c) && (40.0..=45.0).contains(&l2), "{r}");
    assert_eq!(f(&d["b"]), 60.0);
}

/// No feasible design is a negative answer: the result on stdout, exit 1, and an error line naming what the
/// closest design misses and the bounds it sits on.
#[test]
fn impossible_w_min_says_no_design_and_exits_1_naming_the_active_bounds() {
    let out = linkage(&with_fast(&["optimize", "--w-min", "0.9", "--json"]));
    assert_eq!(out.status.code(), Some(1));
    let r: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert!(r["best"].is_null());
    let closest = &r["closest"];
    assert_eq!(closest["feasible"], false);
    assert!(f(&closest["w"]) < 0.9);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("error: no feasible design") && err.contains("< --w-min 0.9"), "{err}");
    assert!(err.contains("active bounds: ") && err.contains("--bounds-"), "{err}");
    let out = linkage(&with_fast(&["optimize", "--w-min", "0.9"]));
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("NONE: no feasible design was found"), "{text}");
    assert!(!text.contains("optimum   A ="), "{text}");
}

/// `optimize --json` is linkage-opt's `PaperOptimum` as serde writes it plus `settings`; `pareto --json` is
/// its `PaperFront` plus `settings` (docs/output-schemas.md).
#[test]
fn json_is_the_serde_schema_plus_settings() {
    let keys = |v: &Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let r = run_json(&with_fast(&["optimize", "--w-min", "0.25", "--json"]));
    assert_eq!(keys(&r), ["best", "closest", "evaluations", "interrupted", "settings", "starts"]);
    assert_eq!(
        keys(&r["best"]),
        ["cover_valid", "cover_violation", "design", "eta", "feasible", "n_total", "n_valid", "w", "w_violation"]
    );
    assert_eq!(keys(&r["best"]["design"]), ["a", "b", "c", "l2"]);
    assert_eq!(keys(&r["starts"][0]), ["best_feasible_eta", "end", "evaluations", "rounds", "score", "start", "stop"]);
    assert_eq!(r["interrupted"], false);
    let p = run_json(&with_fast(&["pareto", "--w-min", "0.25:0.26:0.01", "--json"]));
    assert_eq!(keys(&p), ["interrupted", "rows", "settings"]);
    assert_eq!(keys(&p["rows"][0]), ["optimum", "w_min"]);
    assert_eq!(keys(&p["rows"][0]["optimum"]), ["best", "closest", "evaluations", "interrupted", "starts"]);
    assert_eq!(p["settings"]["w_min"], serde_json::json!([0.25, 0.26]));
}

/// Without `--starts`, `optimize` runs 8 starts and `pareto` 4 a row (its second row adds the warm start
/// from the first); both say so in their settings and in the text.
#[test]
fn optimize_and_pareto_have_their_own_default_starts() {
    let few = ["--step", "1", "--max-evaluations", "40", "--json"];
    let o = run_json(&[&["optimize", "--w-min", "0.25"][..], &few].concat());
    assert_eq!((o["settings"]["starts"].as_u64(), o["starts"].as_array().unwrap().len()), (Some(8), 8));
    let p = run_json(&[&["pareto", "--w-min", "0.25:0.26:0.01"][..], &few].concat());
    assert_eq!(p["settings"]["starts"], 4);
    let per_row: Vec<usize> =
        p["rows"].as_array().unwrap().iter().map(|r| r["optimum"]["starts"].as_array().unwrap().len()).collect();
    assert_eq!(per_row, [4, 5]);
    let text = linkage(&["pareto", "--w-min", "0.25:0.25:0.01", "--step", "1", "--max-evaluations", "40"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("search    4 starts a row (paper solution 1"));
}

#[test]
fn gait_cover_gives_a_design_that_linkage_gait_finds_all_inside() {
    let r = run_json(&with_fast(&["optimize", "--cover", ANKLE, "--joint", "ankle", "--json"]));
    assert_eq!(r["best"]["feasible"], true);
    assert_eq!(r["best"]["cover_valid"], 100);
    assert_eq!(r["settings"]["cover"]["n_samples"], 100);
    let d = &r["best"]["design"];
    let (a, c, l2) = (f(&d["a"]).to_string(), f(&d["c"]).to_string(), f(&d["l2"]).to_string());
    let g = run_json(&["gait", "--a", &a, "--c", &c, "--l2", &l2, "--file", ANKLE, "--json", "--no-fit"]);
    assert_eq!(g["summary"]["n_inside"], 100, "{}", g["summary"]);
}

#[test]
fn bad_arguments_exit_2_naming_the_flag() {
    for (flag, value) in [
        ("--bounds-a", "60:40"),
        ("--bounds-a", "0:40"),
        ("--bounds-a", "40"),
        ("--bounds-c", "-1:20"),
        ("--bounds-c", "5:5"),
        ("--bounds-l2", "nan:70"),
        ("--bounds-l2", "30:inf"),
        ("--bounds-a", "40:2e6"),
        ("--bounds-l2", "1e-9:70"),
        ("--w-min", "1.5"),
        ("--w-min", "-1"),
        ("--starts", "0"),
    ] {
        let out = if flag == "--w-min" {
            linkage(&["optimize", flag, value])
        } else {
            linkage(&["optimize", "--w-min", "0.25", flag, value])
        };
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag) && err.contains(value), "{flag} {value}: {err}");
    }
    // A negative W_min is a value (not a flag) that the range check refuses.
    let err = String::from_utf8_lossy(&linkage(&["optimize", "--w-min", "-1"]).stderr).into_owned();
    assert!(err.contains("must be in [0, 1]"), "{err}");
    // Neither a W_min nor a gait: nothing to constrain.
    assert_eq!(linkage(&["optimize"]).status.code(), Some(2));
    // Tiny steps: a count over the cap, or one that overflowed to an empty sweep (1e-20) before.
    for range in [
        "0.4:0.2:0.01",
        "0.2:0.4",
        "0.2:0.4:0",
        "0.2:1.2:0.1",
        "-0.1:0.4:0.01",
        "0.2:0.4:1e-19",
        "0.2:0.4:1e-20",
        "0:1:1e-300",
    ] {
        let out = linkage(&["pareto", "--w-min", range]);
        assert_eq!(out.status.code(), Some(2), "{range}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--w-min") && err.contains(range), "{range}: {err}");
    }
    // A missing gait file is a runtime error (exit 1), not a usage error.
    let out = linkage(&["optimize", "--cover", "/nonexistent.csv"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("error: "));
}

#[test]
fn pareto_rows_are_feasible_and_eta_does_not_decrease() {
    let out = linkage(&with_fast(&["pareto", "--w-min", "0.20:0.32:0.04", "--csv"]));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("w_min,feasible,a,c,l2,w,eta,n_valid,evaluations"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.iter().map(|r| r[0]).collect::<Vec<_>>(), ["0.2", "0.24", "0.28", "0.32"]);
    let mut prev = 0.0;
    for r in &rows {
        assert_eq!(r[1], "true");
        let (w_min, w, eta): (f64, f64, f64) = (r[0].parse().unwrap(), r[5].parse().unwrap(), r[6].parse().unwrap());
        assert!(w >= w_min);
        assert!(eta >= prev, "{text}");
        prev = eta;
    }
    let j = run_json(&with_fast(&["pareto", "--w-min", "0.25:0.25:0.01", "--json"]));
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["optimum"]["best"]["feasible"], true);
    assert!(f(&rows[0]["optimum"]["best"]["w"]) >= 0.25);
}

/// A stop signal during a sweep (Ctrl-C's SIGINT, SIGTERM, SIGHUP): the rows finished so far on stdout,
/// marked interrupted, and exit 128 + the signal (130 after Ctrl-C), within half a second in the debug
/// profile as in release (issue 31 item 25: the stop is asked inside a row, and a row begun after it makes
/// no evaluation).
#[cfg(unix)]
#[test]
fn pareto_interrupted_by_a_stop_signal_reports_the_finished_rows() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    for (name, signal) in [("INT", SIGINT), ("TERM", SIGTERM), ("HUP", SIGHUP)] {
        // A sweep of many rows on the paper's grid, on two threads whatever the machine has (about 14 s on a
        // 2-vCPU AMD EPYC): interrupted mid-way.
        let child = Command::new(env!("CARGO_BIN_EXE_linkage"))
            .args(["pareto", "--w-min", "0.20:0.40:0.0005", "--starts", "8", "--json"])
            .env("RAYON_NUM_THREADS", "2")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run linkage");
        std::thread::sleep(Duration::from_millis(1500));
        let sent = Instant::now();
        let kill = Command::new("kill").args(["-s", name, &child.id().to_string()]).status().expect("run kill");
        assert!(kill.success(), "kill -s {name}");
        let out = child.wait_with_output().unwrap();
        let took = sent.elapsed();
        assert_eq!(out.status.code(), Some(128 + signal), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(took < Duration::from_millis(500), "stopped {took:?} after signal {signal}");
        let j: Value = serde_json::from_slice(&out.stdout).expect("the partial result as JSON");
        assert_eq!(j["interrupted"], true);
        let rows = j["rows"].as_array().unwrap();
        assert!(rows.len() < 401, "{} rows", rows.len());
        for r in rows {
            assert_eq!(r["optimum"]["interrupted"], false, "only finished rows");
            assert!(f(&r["optimum"]["best"]["w"]) >= f(&r["w_min"]));
        }
    }
}
