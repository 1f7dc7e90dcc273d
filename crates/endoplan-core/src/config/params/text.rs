//! A parameter in words: what it accepts and what its default is ([`Param::accepted`],
//! [`Param::default_text`]), its line of the CLI's help ([`Param::help_line`]), and the flag
//! table of `docs/cli.md` ([`markdown_table`]).

use std::fmt::Write as _;

use crate::config::params::{params, Kind, Length, Param, Scope, Value};

impl Param {
    /// What the parameter accepts, in words: "an integer in [10, 100000]", "a number in (0, 1]",
    /// "one of l2, euclidean", the form of a text.
    pub fn accepted(&self) -> String {
        match self.kind {
            Kind::Word(words) => format!("one of {}", words.join(", ")),
            Kind::Form(form) => form(),
            Kind::OnOff => "on or off".into(),
            Kind::Switch => "given or not".into(),
            Kind::Count(lo, hi) => format!("an integer in [{lo}, {hi}]"),
            Kind::Number(b) => format!("a number in {}", b.interval()),
            Kind::List(len, each) => {
                let count = match len {
                    Length::Output => "r (the system's output length)".to_string(),
                    Length::State => "n (the system's state length)".to_string(),
                    Length::Lambda => "s = m(2h+1)".to_string(),
                    Length::Between(lo, hi) => format!("{lo} to {hi}"),
                };
                if each.lo == -each.hi && !each.open_lo {
                    format!("{count} comma-separated finite numbers, |v| ≤ {:e}", each.hi)
                } else {
                    format!("{count} comma-separated numbers, each in {}", each.interval())
                }
            }
        }
    }

    /// The default in words: the value as the flag writes it, or what an unset value means.
    pub fn default_text(&self) -> String {
        match self.id.default_value() {
            Value::Unset => self.unset.to_string(),
            v => self.show(&v),
        }
    }

    /// The CLI's help of the flag: what it is, what it accepts (a word's choices are listed by
    /// clap) and its default.
    pub fn help_line(&self) -> String {
        let accepted = match self.kind {
            Kind::Word(_) | Kind::OnOff | Kind::Switch => String::new(),
            _ => format!("; {}", self.accepted()),
        };
        format!("{}{accepted} [default: {}]", self.help, self.default_text())
    }
}

/// A table cell: `|` escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The flag table of `docs/cli.md` for the parameters of `scope`: the flag, the Python keyword,
/// the explorer's label, the default and what it accepts, from the declaration.
pub fn markdown_table(scope: Scope) -> String {
    let mut s = String::from("| flag | Python | explorer | default | accepted | what |\n|---|---|---|---|---|---|\n");
    for p in params().iter().filter(|p| p.scope == scope) {
        let code = |t: Option<&str>| t.map_or("–".to_string(), |t| format!("`{t}`"));
        let default = match p.id.default_value() {
            Value::Unset => cell(p.unset),
            v => format!("`{}`", cell(&p.show(&v))),
        };
        let _ = writeln!(
            s,
            "| `--{}` | {} | {} | {default} | {} | {} |",
            p.flag,
            code(p.python),
            p.label.map_or("–".to_string(), cell),
            cell(&p.accepted()),
            cell(p.help)
        );
    }
    s
}
