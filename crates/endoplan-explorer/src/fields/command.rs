//! The command line and the Python call of a request: what the panel's "Copy command" gives.
//! Both are written from the parameter declaration: every planning parameter whose value
//! differs from the default (the system's own for the target, q0 and T) is a flag (`--FLAG
//! VALUE`, as [`Param::show`] writes it, which the CLI parses back to the same value) or a
//! Python keyword.

use endoplan_core::config::params::{Kind, Param};
use endoplan_core::config::{Defaults, ParamId, RecordEvery, Request, Scope, Value};
use endoplan_core::systems::registry;

/// The parameters of `request` that differ from the defaults, in declaration order.
fn differing(request: &Request) -> Vec<(&'static Param, Value)> {
    let info = registry::info(request.system);
    ParamId::of_scope(Scope::Plan)
        .filter_map(|id| {
            let v = request.get(id).filter(|v| *v != Value::Unset)?;
            let default = match id {
                ParamId::Target => Value::Numbers(info.target.clone()),
                ParamId::Q0 => Value::Numbers(info.q0.clone()),
                ParamId::Horizon => Value::Number(info.horizon),
                ParamId::System => return Some((id.param(), v)),
                _ => id.default_value(),
            };
            (v != default).then(|| (id.param(), v))
        })
        .collect()
}

/// `text` as one shell word: as it is when it holds only safe characters, else in single quotes.
fn shell_word(text: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || ",.:+-_=/@%".contains(c);
    if !text.is_empty() && text.chars().all(safe) {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// The `endoplan …` line that runs `request` (with `--record-every` when it is not the default).
pub fn command_line(request: &Request, record_every: RecordEvery) -> String {
    let mut words = vec!["endoplan".to_string()];
    for (p, v) in differing(request) {
        match p.kind {
            Kind::Switch if v == Value::Bool(true) => words.push(format!("--{}", p.flag)),
            Kind::Switch => {}
            _ => words.extend([format!("--{}", p.flag), shell_word(&p.show(&v))]),
        }
    }
    if record_every != Defaults::RECORD_EVERY {
        words.extend(["--record-every".to_string(), record_every.to_string()]);
    }
    words.join(" ")
}

/// A Python string literal of `text`.
fn py_string(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', r"\\").replace('"', "\\\""))
}

/// A Python literal of `value`.
fn py_value(value: &Value) -> String {
    match value {
        Value::Unset => "None".into(),
        Value::Bool(true) => "True".into(),
        Value::Bool(false) => "False".into(),
        Value::Int(v) => v.to_string(),
        Value::Number(v) => format!("{v:?}"),
        Value::Numbers(v) => format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ")),
        Value::Text(t) => py_string(t),
    }
}

/// The Python call that runs `request`: `endoplan.plan(system="ball", target=[…], …)`.
pub fn python_call(request: &Request) -> String {
    let args: Vec<String> =
        differing(request).into_iter().filter_map(|(p, v)| p.python.map(|k| format!("{k}={}", py_value(&v)))).collect();
    format!("endoplan.plan({})", args.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser as _;
    use endoplan::cli::args::Cli;
    use endoplan_core::plan::Plan;

    /// The words of a shell line (single quotes and `\\'` as `shell_word` writes them).
    fn split(line: &str) -> Vec<String> {
        let (mut words, mut word, mut quoted, mut any) = (Vec::new(), String::new(), false, false);
        let mut chars = line.chars();
        while let Some(c) = chars.next() {
            match c {
                '\'' => (quoted, any) = (!quoted, true),
                '\\' if !quoted => {
                    word.extend(chars.next());
                    any = true;
                }
                ' ' if !quoted => {
                    if any || !word.is_empty() {
                        words.push(std::mem::take(&mut word));
                    }
                    any = false;
                }
                c => word.push(c),
            }
        }
        if any || !word.is_empty() {
            words.push(word);
        }
        words
    }

    /// The request the CLI's parser makes of `line`.
    fn cli_of(line: &str) -> Request {
        Cli::try_parse_from(split(line)).unwrap_or_else(|e| panic!("{line}: {e}")).plan.request()
    }

    /// The panel's request as the CLI takes it: what the fields leave to the system's defaults
    /// set to them (the CLI leaves them unset and fills them in at validation).
    fn filled(mut r: Request) -> Request {
        let info = registry::info(r.system);
        r.target.get_or_insert(info.target);
        r.q0.get_or_insert(info.q0);
        r.horizon.get_or_insert(info.horizon);
        r
    }

    #[test]
    fn the_command_line_runs_the_panels_plan_through_the_clis_parser() {
        let requests = [
            Request::default(),
            Request {
                target: Some(vec![1.25, -0.5, 0.1 + 0.2]),
                algorithm: "dc+guard,pinv,transpose".parse().unwrap(),
                gamma: 0.05,
                tol: 3e-7,
                pole_guard: true,
                damping: "adaptive:1e-3:0.5".parse().unwrap(),
                theta_step: "adaptive:1e-4".parse().unwrap(),
                lambda0: Some(vec![0.5; 10]),
                ..Request::default()
            },
            Request { system: endoplan_core::systems::SystemKey::Arm3, ..Request::default() },
        ];
        for r in requests {
            let r = filled(r);
            let line = command_line(&r, Defaults::RECORD_EVERY);
            let parsed = filled(cli_of(&line));
            assert_eq!(parsed, r, "{line}");
            // The plan document `--write-plan` writes of the line is the one the panel saves.
            assert_eq!(Plan::of_request(&parsed).to_toml(), Plan::of_request(&r).to_toml(), "{line}");
        }
        let shortest = command_line(&filled(Request::default()), Defaults::RECORD_EVERY);
        assert_eq!(shortest, "endoplan --system ball");
        let every = command_line(&filled(Request::default()), "1".parse().unwrap());
        assert_eq!(every, "endoplan --system ball --record-every 1");
    }

    #[test]
    fn odd_words_are_quoted_and_python_gets_its_literals() {
        assert_eq!(shell_word("1,2"), "1,2");
        assert_eq!(split(&format!("a {} b", shell_word("x y'z"))), ["a", "x y'z", "b"]);
        let r = Request { gamma: 0.05, target: Some(vec![1.0, 0.5, -0.25]), pole_guard: true, ..Request::default() };
        let call = python_call(&filled(r));
        assert_eq!(call, "endoplan.plan(system=\"ball\", pole_guard=True, target=[1.0, 0.5, -0.25], gamma=0.05)");
    }
}
