//! Presets: the paper's Section 4 problem, its guarded variant and each other system's default
//! problem, each with what is expected of its runs — the paper's claim or the measured result of
//! the docs — to be shown beside the live result.

use endoplan_core::config::{Defaults, Request, RunList, RunWord};
use endoplan_core::systems::SystemKey;

use crate::fields::Fields;
use crate::worker::Row;

/// A preset problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// The paper's Section 4: the ball, pinv and dc (endoplan's defaults).
    Paper,
    /// The same with the pole guard on both runs.
    PaperGuarded,
    /// A system's default problem, with pinv and dc.
    System(SystemKey),
}

/// What is expected of one run of a preset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expectation {
    /// The run's name ("dc", "pinv+guard").
    pub run: &'static str,
    /// The claim in words, with its source.
    pub claim: &'static str,
    /// Whether the final path crosses the watched set (None: not claimed).
    pub crosses: Option<bool>,
    /// Whether the run converges (None: not claimed).
    pub converges: Option<bool>,
}

const fn expect(run: &'static str, claim: &'static str, crosses: Option<bool>) -> Expectation {
    Expectation { run, claim, crosses, converges: Some(true) }
}

impl Preset {
    /// Every preset: the paper's two, then each other system's default.
    pub fn all() -> Vec<Preset> {
        let systems = SystemKey::ALL.iter().filter(|k| **k != Request::default().system).map(|k| Preset::System(*k));
        [Preset::Paper, Preset::PaperGuarded].into_iter().chain(systems).collect()
    }

    /// Its name in the panel.
    pub fn label(self) -> String {
        match self {
            Preset::Paper => "paper §4: pinv, dc".into(),
            Preset::PaperGuarded => "paper §4, guarded: pinv+guard, dc+guard".into(),
            Preset::System(k) => format!("{k}: its default problem"),
        }
    }

    /// Its fields: the problem's, with the CLI's defaults for everything else.
    pub fn fields(self) -> Fields {
        let base = Fields::from_request(&Request::default(), Defaults::RECORD_EVERY);
        match self {
            Preset::Paper => base,
            Preset::PaperGuarded => {
                // The paper's runs (pinv, dc), each with +guard.
                let paper = Request::default();
                let words = paper.algorithm.0.iter().map(|w| RunWord { guard: true, ..*w }).collect();
                let request = Request { algorithm: RunList(words), ..paper };
                Fields::from_request(&request, Defaults::RECORD_EVERY)
            }
            Preset::System(k) => base.with_system(k),
        }
    }

    /// What is expected of each run.
    pub fn expected(self) -> Vec<Expectation> {
        match self {
            Preset::Paper => vec![
                expect("pinv", "the paper: the pseudoinverse rolls through the North Pole", Some(true)),
                expect(
                    "dc",
                    "the paper: the DC inverse never crosses the pole (docs/results.md: it does, once)",
                    Some(false),
                ),
            ],
            Preset::PaperGuarded => vec![
                expect("pinv+guard", "docs/results.md: the guard keeps the final path off the pole", Some(false)),
                expect("dc+guard", "docs/results.md: the guard keeps the final path off the pole", Some(false)),
            ],
            Preset::System(SystemKey::Unicycle) => vec![
                expect("pinv", "docs/systems.md: converges (nothing watched)", None),
                expect("dc", "docs/systems.md: converges (nothing watched)", None),
            ],
            Preset::System(_) => vec![
                expect("pinv", "docs/systems.md: converges, the final path clear of the watched set", Some(false)),
                expect("dc", "docs/systems.md: converges, the final path clear of the watched set", Some(false)),
            ],
        }
    }

    /// Each expectation beside the live result of its run in `rows`: "claim — measured: …, as
    /// expected" or "…, not as expected" (nothing measured yet: "measured: –").
    pub fn verdicts(self, rows: &[Row]) -> Vec<String> {
        self.expected()
            .into_iter()
            .map(|e| {
                let Some(r) = rows.iter().find(|r| r.run == e.run && is_final(&r.status)) else {
                    return format!("{}: {} — measured: –", e.run, e.claim);
                };
                let converged = outcome_word(&r.status) == "converged";
                let holds =
                    e.crosses.is_none_or(|c| c == (r.crossings > 0)) && e.converges.is_none_or(|c| c == converged);
                let verdict = if holds { "as expected" } else { "not as expected" };
                format!("{}: {} — measured: {}, {} crossings: {verdict}", e.run, e.claim, r.status, r.crossings)
            })
            .collect()
    }
}

/// Whether a run's status is its last one.
fn is_final(status: &str) -> bool {
    !matches!(status, "queued" | "running")
}

/// The status without the resolution badge (`--check-resolution`: "converged · resolved").
fn outcome_word(status: &str) -> &str {
    status.split(" · ").next().unwrap_or(status)
}
