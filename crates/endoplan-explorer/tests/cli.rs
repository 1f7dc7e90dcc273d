//! The explorer's command line through the real binary, against the CLI's exit-code table
//! (`endoplan::cli::exit`): bad input exits 2 with the CLI's one-line message, an output it
//! cannot write exits 1; in both cases before any window or GPU, and nothing is written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

use endoplan::cli::exit::Exit;
use endoplan::cli::single::SingleRun;
use endoplan_core::config::{Defaults, Request};

fn explorer(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_endoplan-explorer"));
    c.current_dir(dir).env("XDG_RUNTIME_DIR", dir).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    c
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("endoplan-explorer-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The line the CLI prints for the single run of `request` when it refuses it (its own path:
/// `endoplan::cli::single`, printed as `error: …` by its `main`).
fn cli_error(request: &Request) -> String {
    static STOP: AtomicBool = AtomicBool::new(false);
    let run = SingleRun {
        request,
        record_every: Defaults::RECORD_EVERY,
        record: false,
        sinks: Default::default(),
        json: true,
        require_convergence: false,
        progress: false,
        stop: &STOP,
    };
    format!("error: {}", run.run().expect_err("the CLI refuses it"))
}

#[test]
fn bad_values_exit_2_with_the_clis_one_line_message() {
    let dir = scratch("bad");
    let d = dir.as_path();
    let target = Request { target: Some(vec![1.0, 1.0]), ..Request::default() };
    let gamma = Request { gamma: 0.0, ..Request::default() };
    let cases: Vec<(Vec<&str>, Option<String>)> = vec![
        (vec!["--gamma", "0"], Some(cli_error(&gamma))),
        (vec!["--target", "1,1"], Some(cli_error(&target))),
        (vec!["--window-size", "abc"], None),
        (vec!["--window-size", "100x100"], None),
        (vec!["--max-plans", "0"], None),
        (vec!["--no-such-flag"], None),
        (vec!["--plan", "no-such.toml"], None),
        (vec!["--screenshot-to", "shot.txt"], None),
    ];
    for (args, expected) in cases {
        let out = explorer(d).args(&args).output().expect("the explorer runs");
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(i32::from(Exit::BadInput.code())), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(args[0]), "{args:?}: the message names the flag: {err}");
        if let Some(line) = expected {
            assert_eq!(err.trim_end(), line, "{args:?}: the CLI's message");
        }
    }
    assert_eq!(std::fs::read_dir(d).expect("the directory").count(), 0, "nothing was written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_plan_file_exits_2_naming_the_key_as_the_cli_does() {
    let dir = scratch("plan");
    let plan = dir.join("bad.toml");
    for (content, key) in
        [("gamma = 0\n", "gamma"), ("gama = 0.1\n", "gama"), ("format_version = 99\n", "format_version")]
    {
        let text = if key == "format_version" { content.to_string() } else { format!("format_version = 1\n{content}") };
        std::fs::write(&plan, text).expect("a plan file");
        let out = explorer(&dir).arg("--plan").arg(&plan).output().expect("the explorer runs");
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(i32::from(Exit::BadInput.code())), "{content}: {err}");
        // The CLI's own reading of the file, printed as its `main` prints it.
        let expected = format!("error: {}", endoplan::cli::plan_file::read(&plan).expect_err("the CLI refuses it"));
        assert_eq!(err.trim_end(), expected, "{content}");
        assert!(err.contains(key), "{content}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{content}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_screenshot_into_a_missing_directory_exits_1_and_creates_nothing() {
    let dir = scratch("shot");
    let missing = dir.join("no/such");
    let out = explorer(&dir).arg("--screenshot-to").arg(missing.join("shot.png")).output().expect("the explorer runs");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(i32::from(Exit::NotWritten.code())), "{err}");
    assert!(
        err.starts_with("error: --screenshot-to ") && err.contains("no/such") && err.contains("does not exist"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!dir.join("no").exists(), "the directory was created");
    let _ = std::fs::remove_dir_all(&dir);
}
