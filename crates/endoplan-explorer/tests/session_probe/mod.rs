//! What a long session's memory is made of, for finding what grows (docs/explorer.md, "A long
//! session"); off unless `EXPLORER_SESSION_TRACK` is set, so CI's run pays nothing for it.
//!
//! With `EXPLORER_SESSION_TRACK=DIR` the accounting allocator tracks the callstacks of the live
//! allocations from the session's start (those of 1 KiB to 1 MiB one in 64, larger ones all:
//! re_memory's tiers), and at each census the probe writes to `DIR/plans-N.txt` the allocator's
//! tiers, its top live callstacks (estimated bytes, allocations, the callstack) and the embedded
//! viewer's own account of its memory (`MemUsageTreeCapture` of `re_viewer::App`, flattened to
//! paths); and prints to stderr what grew since the previous census in both.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use rerun::external::re_viewer::external::re_chunk::external::re_byte_size::{MemUsageTree, MemUsageTreeCapture as _};
use rerun::external::re_viewer::external::re_memory::accounting_allocator::{self, TrackingOptions};
use rerun::external::re_viewer::external::re_memory::CallstackStatistics;
use rerun::external::re_viewer::App;

/// The directory of `EXPLORER_SESSION_TRACK`, if set.
fn dir() -> Option<std::path::PathBuf> {
    std::env::var_os("EXPLORER_SESSION_TRACK").map(Into::into)
}

/// Turns the callstack tracking on if asked for; call it before anything is allocated for the
/// session (allocations made before are not tracked).
pub fn start() {
    if dir().is_some() {
        accounting_allocator::set_tracking_options(TrackingOptions::default());
        accounting_allocator::set_tracking_callstacks(true);
    }
}

/// One snapshot: the callstacks' estimated live bytes and allocations by their text, and the
/// viewer's tree as path → bytes.
#[derive(Default)]
pub struct Snapshot {
    callstacks: BTreeMap<String, (usize, usize)>,
    /// By [`generic`] path: bytes and nodes.
    tree: BTreeMap<String, (u64, usize)>,
}

/// The viewer's tree flattened: every node's path (`/`-joined names) and its bytes.
fn flatten(tree: &MemUsageTree, path: &str, out: &mut Vec<(String, u64)>) {
    out.push((path.to_owned(), tree.size_bytes()));
    if let MemUsageTree::Node(node) = tree {
        for child in node.children() {
            flatten(&child.value, &format!("{path}/{}", child.name), out);
        }
    }
}

/// `path` with every id (a run of 16 or more hex digits and dashes) as `*`, so that the nodes of
/// all recordings (or views) of one kind add up to one.
fn generic(path: &str) -> String {
    let (mut out, mut run) = (String::new(), String::new());
    for ch in path.chars().chain(std::iter::once('/')) {
        if ch.is_ascii_hexdigit() || ch == '-' {
            run.push(ch);
            continue;
        }
        out.push_str(if run.len() >= 16 { "*" } else { &run });
        run.clear();
        out.push(ch);
    }
    out.pop();
    out
}

/// The callstack's frames from the allocation's caller on that are not the standard library's,
/// one line.
fn short(stack: &str) -> String {
    let skip = ["core::", "alloc::", "std::", "<alloc::", "<core::", "<std::", "hashbrown::", "<hashbrown::"];
    let frames: Vec<&str> = stack
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("at ") && !l.is_empty())
        .map(|l| l.split_once(": ").map_or(l, |(_, f)| f))
        .collect();
    let caller = frames.iter().position(|f| f.contains("GlobalAlloc>::")).map_or(0, |i| i + 1);
    frames[caller..]
        .iter()
        .filter(|f| !skip.iter().any(|s| f.starts_with(s)))
        .take(10)
        .copied()
        .collect::<Vec<_>>()
        .join(" < ")
}

/// Writes the census after `plans` plans and prints what grew since `prev`; the snapshot.
pub fn census(plans: usize, viewer: &App, prev: &Snapshot) -> Option<Snapshot> {
    let dir = dir()?;
    let stats = accounting_allocator::tracking_stats()?;
    let mib = |b: usize| b as f64 / 1048576.0;
    let mut text = String::new();
    let tiers = [
        ("untracked (< 1 KiB)", stats.untracked),
        ("stochastically tracked", stats.stochastically_tracked),
        ("fully tracked (>= 1 MiB)", stats.fully_tracked),
        ("tracking overhead", stats.overhead),
    ];
    for (name, c) in tiers {
        let _ = writeln!(text, "{name}: {:.1} MiB in {} allocations", mib(c.size), c.count);
    }
    let mut snap = Snapshot::default();
    for c in &stats.top_callstacks {
        let CallstackStatistics { readable_backtrace, .. } = c;
        let e = c.estimated();
        let _ = writeln!(text, "\n== {:.2} MiB in {} allocations\n{readable_backtrace}", mib(e.size), e.count);
        let entry = snap.callstacks.entry(short(readable_backtrace.as_str())).or_default();
        entry.0 += e.size;
        entry.1 += e.count;
    }
    let mut tree = Vec::new();
    flatten(&viewer.capture_mem_usage_tree(), "App", &mut tree);
    text.push_str("\n== the viewer's tree\n");
    for (path, bytes) in &tree {
        let _ = writeln!(text, "{:.3} MiB {path}", *bytes as f64 / 1048576.0);
        let entry = snap.tree.entry(generic(path)).or_default();
        entry.0 += bytes;
        entry.1 += 1;
    }
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join(format!("plans-{plans}.txt")), text);
    eprintln!("{}", growth(plans, &snap, prev));
    Some(snap)
}

/// What grew from `prev` to `snap` by more than 0.5 MiB, largest first.
fn growth(plans: usize, snap: &Snapshot, prev: &Snapshot) -> String {
    let mut grown: Vec<(f64, String)> = Vec::new();
    for (k, (bytes, n)) in &snap.callstacks {
        let (b0, n0) = prev.callstacks.get(k).copied().unwrap_or_default();
        grown.push((*bytes as f64 - b0 as f64, format!("callstack (+{} allocations): {k}", *n as i64 - n0 as i64)));
    }
    for (k, (bytes, n)) in &snap.tree {
        let (b0, n0) = prev.tree.get(k).copied().unwrap_or_default();
        grown.push((*bytes as f64 - b0 as f64, format!("viewer's tree ({n0} -> {n} nodes): {k}")));
    }
    grown.retain(|(d, _)| d.abs() > 0.5 * 1048576.0);
    grown.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out = format!("grown by the census after {plans} plans:");
    for (d, what) in grown.iter().take(40) {
        let _ = write!(out, "\n  {:+.1} MiB {what}", d / 1048576.0);
    }
    out
}
