//! `linkage optimize --linkage FILE` and `--out` through the built binary: bad `[optimize]` sections exit 2
//! naming their key before any search, `--out` is checked before the search and written after the result is
//! printed (also after Ctrl-C, which exits 130), and a written file can be optimised again from elsewhere.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::linkage;

/// A fresh scratch folder of this test.
fn scratch(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_optimize_out").join(name);
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// The humanoid example's text, its gait path left relative (`../data/gait/...`).
fn example_text() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("designs/humanoid-optimize.toml")).unwrap()
}

/// The example with a short search, its gait made absolute, `edit` applied, written into `dir`.
fn short_problem(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let gait = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/gait").display().to_string();
    let text = example_text()
        .replace("../data/gait", &gait)
        .replace("seed = 1", "seed = 1\npopulation = 12\nmax_generations = 2");
    let path = dir.join("problem.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2 and an error naming `key` (and the file), quickly: before any search.
fn refused(file: &Path, key: &str) {
    let t = std::time::Instant::now();
    let o = linkage(&["optimize", "--linkage", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{key}: {}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(key) && e.contains("problem.toml"), "want {key:?} in {e}");
    assert!(e.lines().count() <= 2 && e.len() < 600, "a short message: {e}");
    assert!(t.elapsed().as_secs_f64() < 5.0, "refused before the search");
}

/// Issue 31 items 13 and 14: a population or generation count outside its bounds exits 2 naming the key
/// (not 1 without a key, nor an allocation failure).
#[test]
fn population_and_generations_out_of_bounds_exit_2_naming_the_key() {
    let dir = scratch("bounds");
    for (edit, key) in [
        ("population = 3", "optimize.population"),
        ("population = 100000000000", "optimize.population"),
        ("max_generations = 0", "optimize.max_generations"),
        ("max_generations = 100000000000", "optimize.max_generations"),
    ] {
        let field = edit.split(' ').next().unwrap();
        let file = short_problem(&dir, |t| {
            t.lines()
                .map(|l| if l.starts_with(field) { edit.to_string() } else { l.to_string() })
                .collect::<Vec<_>>()
                .join("\n")
        });
        refused(&file, key);
    }
}

/// Issue 31 item 15: a vector key and one of its components both free is refused, naming both.
#[test]
fn overlapping_free_parameters_are_refused() {
    let dir = scratch("overlap");
    let file = short_problem(&dir, |t| {
        t.replace(
            "\"chain[1].crank_tip[0]\" = [-75, -30]",
            "\"chain[1].crank_tip[0]\" = [-75, -30]\n\"chain[1].crank_tip\" = [[-75, -30], [20, 30], [140, 160]]",
        )
    });
    refused(&file, "chain[1].crank_tip");
    let e = stderr(&linkage(&["optimize", "--linkage", file.to_str().unwrap()]));
    assert!(e.contains("chain[1].crank_tip[0]") && e.contains("once"), "{e}");
}

/// Issue 31 item 17: an objective with no weight is refused.
#[test]
fn an_empty_objective_is_refused() {
    let dir = scratch("objective");
    for objective in ["objective = {}", "objective = { eta = 0, peak_torque = 0 }"] {
        let file = short_problem(&dir, |t| t.replace("objective = \"peak_torque\"", objective));
        refused(&file, "optimize.objective");
    }
}

/// Issue 31 item 18: a servo travel the same check as a chain's servo_range_deg refuses (lo > hi, more than
/// 360 degrees wide) exits 2 naming the key.
#[test]
fn a_bad_servo_travel_exits_2_naming_the_key() {
    let dir = scratch("travel");
    for travel in ["[[80, -80], [-80, 80]]", "[[-80, 80], [-200, 200]]"] {
        let file = short_problem(&dir, |t| t.replace("[[-80, 80], [-80, 80]]", travel));
        refused(&file, "optimize.servo_travel_deg");
    }
}

/// Issue 31 item 19: a range whose end its key refuses (a rod of 1e300 mm) is refused, the number in exponent
/// form.
#[test]
fn a_range_outside_what_the_key_allows_is_refused() {
    let dir = scratch("range");
    let file = short_problem(&dir, |t| t.replace("\"chain[1].rod\" = [120, 200]", "\"chain[1].rod\" = [120, 1e300]"));
    refused(&file, "optimize.free.chain[1].rod");
    let e = stderr(&linkage(&["optimize", "--linkage", file.to_str().unwrap()]));
    assert!(e.contains("1e300") && !e.contains("00000000000"), "{e}");
}

/// Issue 31 item 12: `--out` into a missing folder exits 2 before the search (in a fraction of the search's
/// time), for both problems.
#[test]
fn out_into_a_missing_folder_is_refused_before_the_search() {
    let dir = scratch("missing");
    let file = short_problem(&dir, |t| t);
    let out = dir.join("no-such-folder/best.toml");
    for args in [
        vec!["optimize", "--linkage", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
        vec!["optimize", "--w-min", "0.25", "--out", out.to_str().unwrap()],
    ] {
        let t = std::time::Instant::now();
        let o = linkage(&args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("--out") && stderr(&o).contains("no-such-folder"), "{}", stderr(&o));
        assert!(t.elapsed().as_secs_f64() < 1.0, "checked before the search: {:?}", t.elapsed());
        assert!(o.stdout.is_empty());
    }
}

/// Issue 31 item 10: the written file's gait path holds from the new file's folder, so the optimum, written
/// elsewhere, can be optimised again; a relative path stays relative.
#[test]
fn out_rewrites_the_gait_path_for_the_new_folder() {
    let dir = scratch("rebase");
    // The example's layout (designs/ beside data/gait/), so that its gait path is the example's relative one.
    let csv = "angles_moments_falisse2019_subject1_gait15.csv";
    std::fs::create_dir_all(dir.join("designs")).unwrap();
    std::fs::create_dir_all(dir.join("data/gait")).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(root.join("data/gait").join(csv), dir.join("data/gait").join(csv)).unwrap();
    let text = example_text().replace("seed = 1", "seed = 1\npopulation = 12\nmax_generations = 2");
    let problem = dir.join("designs/problem.toml");
    std::fs::write(&problem, text).unwrap();
    let out = dir.join("results/deeper/best.toml");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let o = linkage(&["optimize", "--linkage", problem.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let written = std::fs::read_to_string(&out).unwrap();
    let gait = written.lines().find(|l| l.starts_with("gait =")).unwrap();
    assert_eq!(gait, format!("gait = \"../../data/gait/{csv}\""));
    let again = linkage(&["optimize", "--linkage", out.to_str().unwrap(), "--json"]);
    assert_eq!(again.status.code(), Some(0), "the written file optimises again: {}", stderr(&again));
}

/// Issue 31 item 11: `--out` with the paper's problem writes the optimum as a design file, which
/// `linkage workspace` reads back to the same W and eta on the same grid.
#[test]
fn out_with_the_paper_problem_writes_the_optimum() {
    let dir = scratch("paper");
    let out = dir.join("paper-best.toml");
    let o = linkage(&[
        "optimize",
        "--w-min",
        "0.25",
        "--step",
        "1",
        "--starts",
        "2",
        "--max-evaluations",
        "150",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = linkage(&["workspace", "--linkage", out.to_str().unwrap(), "--json"]);
    assert_eq!(w.status.code(), Some(0), "{}", stderr(&w));
    let w: serde_json::Value = serde_json::from_slice(&w.stdout).unwrap();
    assert_eq!(w["w"], r["best"]["w"]);
    assert_eq!(w["eta"], r["best"]["eta"]);
    assert_eq!(w["n_total"], r["best"]["n_total"]);
}

/// Issue 31 item 12: after Ctrl-C the best so far is printed and the exit is 130, even when `--out` cannot
/// be written (its folder removed during the search).
#[cfg(unix)]
#[test]
fn ctrl_c_prints_the_result_and_exits_130_even_if_out_fails() {
    use std::process::Stdio;
    let dir = scratch("ctrl-c");
    let gait = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/gait").display().to_string();
    // A long search (about ten times the example's), stopped early.
    let text = example_text().replace("../data/gait", &gait).replace("seed = 1", "seed = 1\npopulation = 800");
    let file = dir.join("problem.toml");
    std::fs::write(&file, text).unwrap();
    let outdir = dir.join("out");
    std::fs::create_dir_all(&outdir).unwrap();
    let out = outdir.join("best.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_linkage"))
        .args(["optimize", "--linkage", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    std::fs::remove_dir_all(&outdir).unwrap();
    let kill = Command::new("kill").args(["-s", "INT", &child.id().to_string()]).status().expect("run kill");
    assert!(kill.success(), "kill -s INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("the result on stdout");
    assert_eq!(r["interrupted"], true);
    assert!(stderr(&o).contains("cannot write"), "{}", stderr(&o));
}

/// `designs/{name}.toml` with a short `[optimize]` section of `objective` (and `extra`) along the gait, written
/// into `dir`.
fn linear_problem(dir: &Path, name: &str, objective: &str, extra: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gait = root.join("data/gait/angles_moments_falisse2019_subject1_gait15.csv");
    let text = std::fs::read_to_string(root.join(format!("designs/{name}.toml"))).unwrap()
        + &format!(
            "\n[optimize]\nobjective = {objective}\ngait = {:?}\nmass_kg = 40\nseed = 3\npopulation = 12\n\
             max_generations = 4\n{extra}[optimize.free]\n\"chain[1].foot_joint[0]\" = [-60, -40]\n\
             \"chain[2].foot_joint[0]\" = [-60, -40]\n",
            gait.display().to_string()
        );
    let path = dir.join("problem.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A linear design's force objective runs: the JSON evaluation gives `peak_force` and `rms_force` (N, the
/// objective here) and no torques; the text names the actuator force in N; the mixed design's text gives
/// both kinds. A servo's torque or travel asked of the linear design exits 2 naming the key.
#[test]
fn a_linear_design_optimises_its_forces() {
    let dir = scratch("linear");
    let file = linear_problem(&dir, "linear-example", "\"peak_force\"", "");
    let o = linkage(&["optimize", "--linkage", file.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let e = &r["evaluation"];
    assert!(e["peak_force"].as_f64().unwrap() > 100.0 && e["rms_force"].as_f64().unwrap() > 0.0, "{e}");
    assert_eq!(e["peak_force"], r["objective"]);
    assert!(e["peak_torque"].is_null() && e["rms_torque"].is_null(), "{e}");
    let o = linkage(&["optimize", "--linkage", file.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("peak actuator force") && text.contains(" N,") && !text.contains("servo torque"), "{text}");
    let file = linear_problem(&dir, "mixed-example", "{ peak_force = 1, peak_torque = 10 }", "");
    let text =
        String::from_utf8_lossy(&linkage(&["optimize", "--linkage", file.to_str().unwrap()]).stdout).into_owned();
    assert!(text.contains("peak actuator force") && text.contains("peak servo torque"), "{text}");
    for (objective, extra, key) in [
        ("\"rms_torque\"", "", "optimize.objective"),
        ("{ peak_force = 1, peak_torque = 0.5 }", "", "optimize.objective.peak_torque"),
        ("\"peak_force\"", "servo_travel_deg = [[-80, 80], [-80, 80]]\n", "optimize.servo_travel_deg"),
    ] {
        let file = linear_problem(&dir, "linear-example", objective, extra);
        refused(&file, key);
        let e = stderr(&linkage(&["optimize", "--linkage", file.to_str().unwrap()]));
        assert!(e.contains("the linkage has no servo"), "{e}");
    }
}
