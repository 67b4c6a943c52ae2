//! `linkage workspace` through the built binary: the README's example, and bad design flags.

use std::process::{Command, Output};

fn linkage(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_linkage")).args(args).output().expect("run linkage")
}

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
