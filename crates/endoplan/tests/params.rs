//! The command line against the core's parameter declaration: every declared parameter is a
//! flag of the commands that take it, with the declared range, default and choices in its help,
//! and refused out of its range; `docs/cli.md`'s flag tables are the declaration's; the README's
//! library example is `examples/paper.rs`, which `cargo test` builds.

use std::path::Path;

use clap::CommandFactory;
use endoplan::cli::args::Cli;
use endoplan_core::config::params::{params, text::markdown_table, Kind, Param};
use endoplan_core::config::Scope;

/// The commands that take a parameter of `scope`: the single run and `sweep` for a planning
/// parameter, `sweep` for the sweep's.
fn commands(scope: Scope) -> Vec<clap::Command> {
    let cli = Cli::command();
    let sweep = cli.find_subcommand("sweep").expect("a sweep subcommand").clone();
    match scope {
        Scope::Plan => vec![cli, sweep],
        Scope::Sweep => vec![sweep],
    }
}

fn flag<'c>(cmd: &'c clap::Command, p: &Param) -> Option<&'c clap::Arg> {
    cmd.get_arguments().find(|a| a.get_long() == Some(p.flag))
}

#[test]
fn every_declared_parameter_is_a_flag_with_its_help_range_default_and_choices() {
    for p in params() {
        for cmd in commands(p.scope) {
            let name = cmd.get_name().to_string();
            let a = flag(&cmd, p).unwrap_or_else(|| panic!("{name} has no --{}", p.flag));
            let help = a.get_help().map(ToString::to_string).unwrap_or_default();
            assert!(help.starts_with(p.help), "{name} --{}: {help}", p.flag);
            assert!(help.ends_with(&format!("[default: {}]", p.default_text())), "{name} --{}: {help}", p.flag);
            let choices: Vec<String> = a.get_possible_values().iter().map(|v| v.get_name().to_string()).collect();
            match p.kind {
                Kind::Word(words) => assert_eq!(choices, words, "--{}", p.flag),
                Kind::OnOff => assert_eq!(choices, ["on", "off"]),
                Kind::Switch => assert_eq!(a.get_num_args().map(|n| n.takes_values()), Some(false)),
                _ => assert!(help.contains(&p.accepted()), "{name} --{}: {help}", p.flag),
            }
        }
    }
    // The single run takes no sweep parameter.
    let cli = Cli::command();
    for p in params().iter().filter(|p| p.scope == Scope::Sweep) {
        assert!(flag(&cli, p).is_none(), "--{} is the sweep's", p.flag);
    }
}

#[test]
fn every_count_is_refused_just_outside_its_declared_range_by_the_binary() {
    for p in params() {
        let Kind::Count(lo, hi) = p.kind else { continue };
        let mut bad = vec![(hi as u128 + 1).to_string()];
        if lo > 0 {
            bad.push((lo - 1).to_string());
        }
        for v in bad {
            let mut cmd = assert_cmd::Command::cargo_bin("endoplan").unwrap();
            if p.scope == Scope::Sweep {
                cmd.args(["sweep", "--quiet"]);
            } else {
                cmd.arg("--no-record");
            }
            let out = cmd.arg(format!("--{}", p.flag)).arg(&v).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            let expected = format!("error: --{} {v} is out of range: expected an integer in [{lo}, {hi}]", p.flag);
            assert_eq!(out.status.code(), Some(2), "--{} {v}: {err}", p.flag);
            assert_eq!(err.trim_end(), expected);
        }
    }
}

/// The text between `<!-- params:NAME begin … -->` and `<!-- params:NAME end -->`.
fn section(text: &str, name: &str) -> Option<(usize, usize)> {
    let begin = format!("<!-- params:{name} begin");
    let start = text.find(&begin)?;
    let start = start + text[start..].find('\n')? + 1;
    let end = start + text[start..].find(&format!("<!-- params:{name} end -->"))?;
    Some((start, end))
}

/// `docs/cli.md`'s two flag tables are the declaration's; `ENDOPLAN_BLESS=1` writes them.
#[test]
fn the_docs_flag_tables_are_the_declarations() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/cli.md");
    let mut text = std::fs::read_to_string(&path).unwrap();
    let mut stale = Vec::new();
    for (scope, name) in [(Scope::Plan, "plan"), (Scope::Sweep, "sweep")] {
        let (start, end) = section(&text, name).unwrap_or_else(|| panic!("docs/cli.md has no params:{name} section"));
        let want = markdown_table(scope);
        if text[start..end] != want {
            stale.push(name);
            text.replace_range(start..end, &want);
        }
    }
    if !stale.is_empty() && std::env::var_os("ENDOPLAN_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
        return;
    }
    assert!(
        stale.is_empty(),
        "docs/cli.md's {stale:?} flag table differs from the declaration (crates/endoplan-core/src/config/params/table.rs); \
         regenerate it with: ENDOPLAN_BLESS=1 cargo test -p endoplan --test params"
    );
}

/// The README's library example ("Use it as a library") is `crates/endoplan-core/examples/paper.rs`
/// without its doc comment; `cargo test` builds that example, so the front door's code cannot
/// drift from the core's API unnoticed (it once named enum variants that no longer existed).
#[test]
fn the_readmes_library_example_is_the_built_paper_example() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let example = std::fs::read_to_string(root.join("crates/endoplan-core/examples/paper.rs")).unwrap();
    let open = "```rust\n";
    let start = readme.find(open).expect("a rust block in the README") + open.len();
    let end = start + readme[start..].find("```").expect("the end of the README's rust block");
    let body: String = example.lines().filter(|l| !l.starts_with("//!")).map(|l| format!("{l}\n")).collect();
    assert_eq!(&readme[start..end], body.trim_start_matches('\n'), "README.md's rust block against examples/paper.rs");
}
