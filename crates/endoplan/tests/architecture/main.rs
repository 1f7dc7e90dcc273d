//! The architecture, checked on the sources of the workspace's four crates: inside each crate the
//! module import graph has no circle and no arrow runs from a lower layer up to a higher one;
//! between the crates, arrows only run down (the core ← the application ← the explorer; Python →
//! the core and, for its recorders, the application), and the core depends on no Rerun, clap or
//! indicatif.
//!
//! How: every `.rs` file under a crate's `src` is a node (its module path: `method/planner.rs` is
//! `method::planner`, `sweep/mod.rs` is `sweep`); test code is left out (the files `tests.rs` and
//! `testing.rs`, and everything from a file's first `#[cfg(test)]` on: the crates keep their tests
//! at the end of a file). Comments and string literals are removed, then every path that names a
//! module of the same crate is an arrow from the file to the longest module prefix of the path:
//! `crate::a::b::Item`, `super::…`, `self::…`, a child module's `child::…`, and the paths of `use`
//! trees with their braces expanded. `mod` declarations are not arrows (they are the tree itself).
//! A path whose first segment is another workspace crate's library name is an arrow to that
//! crate, as is a dependency in the crate's `Cargo.toml` (`[dependencies]`; the binaries'
//! `main.rs` count here too).
//!
//! The layers, from the bottom up ([`CRATES`]; a module's layer is that of its first path
//! segment, the crate root is the top, and every top-level module must have one): an arrow may
//! stay in its layer or go down.

mod source;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use source::{collect, module, paths, read_crate, strip, Sources};

/// A layer: the top-level modules in it.
type Layer = &'static [&'static str];

/// The core's layers, bottom first.
const CORE_LAYERS: &[Layer] = &[
    &["numerics"],
    &["model"],
    &["watch"],
    &["method"],
    &["systems"],
    &["config"],
    &["report"],
    &["session"],
    &["sweep"],
    &["plan"],
];
/// The application's layers, bottom first (the core is below all of them).
const APP_LAYERS: &[Layer] = &[&["output"], &["sweep"], &["cli"]];
/// The explorer's layers, bottom first: the viewer's log channel, frame timing and bounded lists; the panel's
/// logic without UI, a finished plan's export and a pinned plan; a plan, a drag's preview or a
/// sweep on a thread; the controller without UI (plans, previews, live mode, history, plan
/// files, pins, the sweep); the panels, one per tab, which draw from the controller and return
/// actions; the window, which carries them out; the headless harness.
const EXPLORER_LAYERS: &[Layer] = &[
    &["sink", "frame_stats", "bounded"],
    &["fields", "export", "reference"],
    &["worker", "preview", "sweep_tab"],
    &["controller"],
    &["panels"],
    &["app"],
    &["headless"],
];
/// The Python module's layers, bottom first: the conversions of arguments and results and
/// Ctrl-C; the recordings (the application's recorders); a plan's run as Python sees it; the
/// functions Python calls.
const PYTHON_LAYERS: &[Layer] =
    &[&["args", "convert", "interrupt"], &["rrd"], &["run"], &["plan", "plan_file", "sweep", "systems"]];

/// A crate of the workspace.
struct Crate {
    /// Its package name (`Cargo.toml`).
    package: &'static str,
    /// Its library's name in paths (`endoplan_core::…`).
    lib: &'static str,
    /// Its folder, from the workspace root.
    dir: &'static str,
    /// Its layers, bottom first.
    layers: &'static [Layer],
    /// The workspace crates it may use (all of them listed before it in [`CRATES`]).
    uses: &'static [&'static str],
    /// Problems known and left to an issue: each must still be found (remove it once fixed),
    /// and no other.
    known: &'static [&'static str],
}

/// The workspace's crates, bottom first. Python uses the application for its recorders only
/// (the optional dependency of its cargo feature `rrd`, in its module `rrd`).
const CRATES: &[Crate] = &[
    Crate {
        package: "endoplan-core",
        lib: "endoplan_core",
        dir: "crates/endoplan-core",
        layers: CORE_LAYERS,
        uses: &[],
        known: &[],
    },
    Crate {
        package: "endoplan",
        lib: "endoplan",
        dir: "crates/endoplan",
        layers: APP_LAYERS,
        uses: &["endoplan-core"],
        known: &[],
    },
    Crate {
        package: "endoplan-explorer",
        lib: "endoplan_explorer",
        dir: "crates/endoplan-explorer",
        layers: EXPLORER_LAYERS,
        uses: &["endoplan-core", "endoplan"],
        known: &[],
    },
    Crate {
        package: "endoplan-py",
        lib: "_endoplan",
        dir: "python",
        layers: PYTHON_LAYERS,
        uses: &["endoplan-core", "endoplan"],
        known: &[],
    },
];

/// Crates the core must not depend on (it builds without them).
const NOT_IN_THE_CORE: &[&str] = &["rerun", "clap", "indicatif"];

fn check_crate(package: &str) {
    let c = CRATES.iter().find(|c| c.package == package).expect("a crate of CRATES");
    let sources = read_crate(&workspace().join(c.dir).join("src"));
    let mut problems = check(&sources, c.layers);
    problems.extend(unlayered(&sources, c.layers));
    let fixed: Vec<&&str> = c.known.iter().filter(|k| !problems.iter().any(|p| p == *k)).collect();
    problems.retain(|p| !c.known.contains(&p.as_str()));
    assert!(problems.is_empty(), "{package}:\n{}", problems.join("\n"));
    assert!(fixed.is_empty(), "{package}: fixed, remove from its known problems: {fixed:?}");
}

#[test]
fn the_core_has_no_circle_and_no_arrow_up() {
    check_crate("endoplan-core");
}

#[test]
fn the_application_has_no_circle_and_no_arrow_up() {
    check_crate("endoplan");
}

#[test]
fn the_explorer_has_no_circle_and_no_arrow_up() {
    check_crate("endoplan-explorer");
}

#[test]
fn the_python_module_has_no_circle_and_no_arrow_up() {
    check_crate("endoplan-py");
}

/// Every workspace crate the manifest or the sources of a crate name is one it may use, and
/// each crate may use only crates below it; the core depends on none of [`NOT_IN_THE_CORE`].
#[test]
fn arrows_between_the_crates_only_run_down() {
    let members = workspace_members();
    let listed: BTreeSet<String> = CRATES.iter().map(|c| c.dir.to_string()).collect();
    assert_eq!(members, listed, "CRATES lists the workspace's members");
    let mut problems = Vec::new();
    for (i, c) in CRATES.iter().enumerate() {
        let below: Vec<&str> = CRATES[..i].iter().map(|b| b.package).collect();
        problems.extend(c.uses.iter().filter(|u| !below.contains(u)).map(|u| format!("{} may not use {u}", c.package)));
        let mut named = crate_arrows(c);
        named.extend(manifest_dependencies(&workspace().join(c.dir).join("Cargo.toml")));
        for other in CRATES.iter().filter(|o| o.package != c.package && named.contains(o.package)) {
            if !c.uses.contains(&other.package) {
                problems.push(format!("arrow between crates: {} → {}", c.package, other.package));
            }
        }
    }
    let core = manifest_dependencies(&workspace().join("crates/endoplan-core/Cargo.toml"));
    problems.extend(NOT_IN_THE_CORE.iter().filter(|d| core.contains(**d)).map(|d| format!("the core depends on {d}")));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Python names the application in one module, `rrd` (its recorders, behind the cargo feature
/// `rrd`): everything else of the package sits on the core alone.
#[test]
fn python_uses_the_application_only_for_its_recorders() {
    let dir = workspace().join("python/src");
    let mut files = Vec::new();
    collect(&dir, &mut files);
    let mut naming: Vec<String> = files
        .iter()
        .filter(|f| {
            let text = strip(&std::fs::read_to_string(f).unwrap());
            paths(&text).iter().any(|p| p.first().map(String::as_str) == Some("endoplan"))
        })
        .map(|f| f.strip_prefix(&dir).unwrap().display().to_string())
        .collect();
    naming.sort();
    assert_eq!(naming, ["rrd.rs"], "the Python modules that name the application crate");
}

/// The checker finds what it is for: a circle, an arrow up, and not the allowed arrows.
#[test]
fn the_checker_finds_a_circle_and_an_arrow_up() {
    let layers: &[Layer] = &[&["low"], &["high"]];
    let src = |pairs: &[(&str, &str)]| -> Sources { pairs.iter().map(|(m, t)| (module(m), strip(t))).collect() };
    let fine = src(&[
        ("", "pub mod low; pub mod high;"),
        ("low", "pub mod a; pub mod b; pub use a::X;"),
        ("low::a", "use super::b::Y; // crate::high is only in a comment\n"),
        ("low::b", "pub struct Y; const S: &str = \"crate::high::Z\";"),
        ("high", "use crate::low::{a::X, b::{self, Y}};"),
    ]);
    assert_eq!(check(&fine, layers), Vec::<String>::new());
    assert_eq!(unlayered(&fine, layers), Vec::<String>::new());
    let up =
        src(&[("", "pub mod low; pub mod high;"), ("low", "fn f() { crate::high::g() }"), ("high", "pub fn g() {}")]);
    let found = check(&up, layers);
    assert!(found.len() == 1 && found[0].contains("arrow up: low (layer low) → high (layer high)"), "{found:?}");
    let circle = src(&[
        ("", "pub mod low;"),
        ("low", "pub mod a; pub mod b;"),
        ("low::a", "use crate::low::b::Y;"),
        ("low::b", "pub struct Y; fn f() { super::a::g() }"),
    ]);
    let found = check(&circle, layers);
    assert!(found.len() == 1 && found[0].contains("circle: low::a → low::b → low::a"), "{found:?}");
    let stray = src(&[("", "pub mod low; pub mod other;"), ("low", ""), ("other", "")]);
    assert_eq!(unlayered(&stray, layers), ["module other has no layer"]);
    let manifest = "[package]\nname = \"x\"\n[dependencies]\nendoplan = { path = \"../endoplan\" }\n\
                    rerun.workspace = true\n[dev-dependencies]\nclap = \"4\"\n";
    assert_eq!(dependencies_of(manifest), BTreeSet::from(["endoplan".to_string(), "rerun".to_string()]));
}

/// The workspace's root folder.
fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("..")
}

/// The `members` of the workspace's `Cargo.toml` (written on one line).
fn workspace_members() -> BTreeSet<String> {
    let text = std::fs::read_to_string(workspace().join("Cargo.toml")).unwrap();
    let line = text.lines().find(|l| l.trim_start().starts_with("members")).expect("members = [...]");
    line.split('"').skip(1).step_by(2).map(String::from).collect()
}

/// The packages of a manifest's `[dependencies]` (and `[build-dependencies]`), not its
/// dev-dependencies.
fn manifest_dependencies(path: &Path) -> BTreeSet<String> {
    dependencies_of(&std::fs::read_to_string(path).unwrap())
}

fn dependencies_of(manifest: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut inside = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == "[dependencies]" || line == "[build-dependencies]";
        } else if inside {
            let key = line.split(['=', '.']).next().unwrap_or("").trim();
            if !key.is_empty() && !key.starts_with('#') {
                out.insert(key.to_string());
            }
        }
    }
    out
}

/// The workspace crates (packages) whose library `c`'s sources, its binaries' included, name.
fn crate_arrows(c: &Crate) -> BTreeSet<String> {
    let mut files = Vec::new();
    collect(&workspace().join(c.dir).join("src"), &mut files);
    let mut out = BTreeSet::new();
    for f in files {
        for path in paths(&strip(&std::fs::read_to_string(&f).unwrap())) {
            let first = path.first().map(String::as_str);
            if let Some(other) = CRATES.iter().find(|o| Some(o.lib) == first && o.package != c.package) {
                out.insert(other.package.to_string());
            }
        }
    }
    out
}

/// The top-level modules that no layer lists, one line each.
fn unlayered(sources: &Sources, layers: &[Layer]) -> Vec<String> {
    let tops: BTreeSet<&String> = sources.keys().filter_map(|m| m.first()).collect();
    tops.into_iter()
        .filter(|t| !layers.iter().any(|l| l.contains(&t.as_str())))
        .map(|t| format!("module {t} has no layer"))
        .collect()
}

/// The arrows of every module, then the circles and the arrows up, one line each.
fn check(sources: &Sources, layers: &[Layer]) -> Vec<String> {
    let modules: BTreeSet<Vec<String>> = sources.keys().cloned().collect();
    let graph: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> =
        sources.iter().map(|(m, text)| (m.clone(), arrows(m, text, &modules))).collect();
    let mut problems = Vec::new();
    let layer = |m: &Vec<String>| {
        m.first().map_or(layers.len(), |s| layers.iter().position(|l| l.contains(&s.as_str())).unwrap_or(layers.len()))
    };
    for (from, tos) in &graph {
        for to in tos {
            if layer(to) > layer(from) {
                let name = |m: &Vec<String>| m.first().cloned().unwrap_or_else(|| "crate".into());
                problems.push(format!(
                    "arrow up: {} (layer {}) → {} (layer {})",
                    show(from),
                    name(from),
                    show(to),
                    name(to)
                ));
            }
        }
    }
    problems.extend(
        circles(&graph)
            .into_iter()
            .map(|c| format!("circle: {}", c.iter().chain(c.first()).map(|m| show(m)).collect::<Vec<_>>().join(" → "))),
    );
    problems
}

fn show(m: &[String]) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

/// The modules `text` (the source of module `me`) names, other than itself.
fn arrows(me: &[String], text: &str, modules: &BTreeSet<Vec<String>>) -> BTreeSet<Vec<String>> {
    let mut out = BTreeSet::new();
    for path in paths(text) {
        let Some(abs) = absolute(me, &path, modules) else { continue };
        let target = (0..=abs.len()).rev().map(|n| abs[..n].to_vec()).find(|p| modules.contains(p));
        if let Some(t) = target.filter(|t| t != me) {
            out.insert(t);
        }
    }
    out
}

/// `path` from module `me` as a path from the crate root, if it names this crate.
fn absolute(me: &[String], path: &[String], modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    let first = path.first()?;
    let mut base: Vec<String> = match first.as_str() {
        "crate" => Vec::new(),
        "self" => me.to_vec(),
        "super" => me.to_vec(),
        _ => {
            let child = me.iter().chain([first]).cloned().collect::<Vec<_>>();
            if !modules.contains(&child) {
                return None;
            }
            me.to_vec()
        }
    };
    let mut rest = path;
    if first == "crate" || first == "self" {
        rest = &path[1..];
    }
    while rest.first().is_some_and(|s| s == "super") {
        base.pop()?;
        rest = &rest[1..];
    }
    base.extend(rest.iter().cloned());
    Some(base)
}

/// Every circle of the graph (one per strongly connected component of more than one module),
/// as the modules along one cycle through it.
fn circles(graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<Vec<Vec<String>>> {
    let mut found = Vec::new();
    let mut done: BTreeSet<Vec<String>> = BTreeSet::new();
    for start in graph.keys() {
        if done.contains(start) {
            continue;
        }
        if let Some(cycle) = cycle_through(graph, start) {
            done.extend(cycle.iter().cloned());
            found.push(cycle);
        }
    }
    found
}

/// A shortest cycle from `start` back to itself (breadth first), if there is one.
fn cycle_through(
    graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
    start: &Vec<String>,
) -> Option<Vec<Vec<String>>> {
    let mut parent: BTreeMap<Vec<String>, Vec<String>> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([start.clone()]);
    while let Some(m) = queue.pop_front() {
        for next in graph.get(&m).into_iter().flatten() {
            if next == start {
                let mut cycle = vec![m.clone()];
                while let Some(p) = parent.get(cycle.last()?) {
                    cycle.push(p.clone());
                }
                cycle.reverse();
                return Some(cycle);
            }
            if !parent.contains_key(next) && next != start {
                parent.insert(next.clone(), m.clone());
                queue.push_back(next.clone());
            }
        }
    }
    None
}
