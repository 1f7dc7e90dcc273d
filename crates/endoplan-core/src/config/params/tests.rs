//! The declaration against the values that hold the parameters: every id has its entry, every
//! name is unique, every default and range is the one validation applies.

use super::*;
use crate::systems::ball::RollingBall;

fn plan_ids() -> Vec<ParamId> {
    ParamId::of_scope(Scope::Plan).collect()
}

#[test]
fn every_id_has_its_entry_and_every_name_is_unique() {
    for (i, p) in params().iter().enumerate() {
        assert_eq!(p.id, ParamId::ALL[i]);
        assert_eq!(p.id.param().id, p.id);
        assert_eq!(ParamId::of_flag(p.flag), Some(p.id));
        assert_eq!(ParamId::of_name(p.name), Some(p.id));
        assert_eq!(p.flag, p.name.replace('_', "-"), "the flag is the name with dashes");
        assert!(!p.help.is_empty() && !p.help.ends_with('.'), "{}: one sentence without its full stop", p.name);
        assert_eq!(p.unset.is_empty(), !p.id.optional(), "{}: an optional parameter says what unset means", p.name);
    }
    let mut pythons: Vec<&str> = params().iter().filter_map(|p| p.python).collect();
    let n = pythons.len();
    pythons.sort_unstable();
    pythons.dedup();
    assert_eq!(pythons.len(), n, "the Python keywords are distinct");
    assert_eq!(plan_ids().len(), 18);
}

/// The shape a kind's value has.
fn fits(kind: Kind, v: &Value) -> bool {
    matches!(
        (kind, v),
        (Kind::Word(_) | Kind::Form(_), Value::Text(_))
            | (Kind::OnOff | Kind::Switch, Value::Bool(_))
            | (Kind::Count(..), Value::Int(_))
            | (Kind::Number(_), Value::Number(_))
            | (Kind::List(..), Value::Numbers(_))
            | (_, Value::Unset)
    )
}

#[test]
fn every_planning_parameter_is_held_by_the_request_with_its_kind_and_reads_back() {
    let r = Request::default();
    for id in plan_ids() {
        let p = id.param();
        let v = r.get(id).unwrap_or_else(|| panic!("{id}: the request holds it"));
        assert!(fits(p.kind, &v), "{id}: {v:?} is not a {:?}", p.kind);
        assert_eq!(v, id.default_value());
        let mut again = r.clone();
        again.set(id, v.clone()).unwrap();
        assert_eq!(again, r, "{id}: set(get()) changes nothing");
        if v != Value::Unset {
            assert_eq!(p.parse(&p.show(&v)).unwrap(), v, "{id}: the text of the default reads back");
        }
    }
    for id in ParamId::of_scope(Scope::Sweep) {
        assert_eq!(r.get(id), None, "{id}");
        let e = Request::default().set(id, Value::Unset).unwrap_err();
        assert_eq!(e.flag(), id);
    }
}

#[test]
fn the_defaults_are_the_cores() {
    let text = |id: ParamId| id.param().show(&id.default_value());
    assert_eq!(text(ParamId::Gamma), Defaults::GAMMA.to_string());
    assert_eq!(text(ParamId::Algorithm), "pinv,dc");
    assert_eq!(text(ParamId::PoleGuard), "off");
    assert_eq!(text(ParamId::Seed), Defaults::SEED.to_string());
    assert_eq!(ParamId::Target.default_value(), Value::Unset);
    assert!(ParamId::Target.optional() && !ParamId::Steps.optional());
}

/// The request with `id` set to `v`, validated for the ball.
fn validate(id: ParamId, v: Value) -> Result<(), ConfigError> {
    let mut r = Request::default();
    r.set(id, v)?;
    r.validate_for(RollingBall::default()).map(|_| ())
}

#[test]
fn every_declared_range_is_the_one_validation_applies() {
    for id in plan_ids() {
        match id.param().kind {
            Kind::Number(b) => {
                let inside = if b.open_lo { (b.lo + b.hi) / 2.0 } else { b.lo };
                assert_eq!(validate(id, Value::Number(inside)), Ok(()), "{id} {inside}");
                assert_eq!(validate(id, Value::Number(b.hi)), Ok(()), "{id} {}", b.hi);
                let below = if b.open_lo { b.lo } else { b.lo - b.lo.abs().max(1e-300) };
                for bad in [below, b.hi * (1.0 + 1e-12) + 1e-300, f64::NAN] {
                    let e = validate(id, Value::Number(bad)).unwrap_err();
                    assert_eq!(e.flag(), id, "{id} {bad}: {e}");
                    assert!(e.to_string().contains(&b.interval()), "{id}: {e}");
                }
            }
            Kind::Count(lo, hi) => {
                for ok in [lo, hi] {
                    assert_eq!(validate(id, Value::Int(ok)), Ok(()), "{id} {ok}");
                    assert_eq!(id.param().parse(&ok.to_string()), Ok(Value::Int(ok)));
                }
                let range = format!("[{lo}, {hi}]");
                let mut bad = vec![hi + 1];
                bad.extend(lo.checked_sub(1));
                for v in bad {
                    let e = validate(id, Value::Int(v)).unwrap_err();
                    assert!(e.flag() == id && e.to_string().contains(&range), "{id} {v}: {e}");
                    let e = id.param().parse(&v.to_string()).unwrap_err();
                    assert!(e.flag() == id && e.to_string().contains(&range), "{id} {v}: {e}");
                }
            }
            _ => {}
        }
    }
}

#[test]
fn values_of_the_wrong_shape_or_text_name_the_parameter() {
    let e = Request::default().set(ParamId::Gamma, Value::Text("0.1".into())).unwrap_err();
    assert_eq!(e.to_string(), "--gamma: expected a number, got a text");
    let e = Request::default().set(ParamId::Pinv, Value::Text("l1".into())).unwrap_err();
    assert_eq!(e.to_string(), "--pinv 'l1': 'l1' is not one of l2, euclidean");
    let e = Request::default().set(ParamId::Steps, Value::Unset).unwrap_err();
    assert_eq!(e.flag(), ParamId::Steps, "{e}");
    let e = ParamId::Gamma.param().parse("abc").unwrap_err();
    assert_eq!(e.to_string(), "--gamma 'abc': not a number; expected a number in (0, 1]");
    let e = ParamId::Target.param().parse("1,a,2").unwrap_err();
    assert!(e.to_string().starts_with("--target '1,a,2': 'a' is not a number"), "{e}");
    let e = ParamId::PoleGuard.param().parse("maybe").unwrap_err();
    assert_eq!(e.to_string(), "--pole-guard 'maybe': not on or off; expected on or off");
}

#[test]
fn the_help_and_the_docs_say_the_declared_range_and_default() {
    let steps = ParamId::Steps.param().help_line();
    assert!(steps.contains("[10, 100000]") && steps.ends_with("[default: 1000]"), "{steps}");
    let target = ParamId::Target.param().help_line();
    assert!(target.contains("[default: the system's"), "{target}");
    let table = text::markdown_table(Scope::Plan);
    assert_eq!(table.lines().count(), 2 + plan_ids().len());
    assert!(
        table.contains("| `--max-iter` | `max_iter` | max-iter | `20000` | an integer in [0, 100000] |"),
        "{table}"
    );
    assert!(table.contains("| `--algorithm` | `runs` |"), "{table}");
    assert!(table.contains("| a number in [1e-13, 1000] |"), "{table}");
}
