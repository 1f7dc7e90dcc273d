use super::*;
use endoplan_core::config::params::Value;

#[test]
fn defaults_are_the_papers_problem() {
    let c = Fields::default().check().unwrap();
    assert_eq!(
        c.request,
        Request {
            target: c.request.target.clone(),
            q0: c.request.q0.clone(),
            horizon: Some(2.0),
            ..Request::default()
        }
    );
    assert_eq!(c.name, "ball · target (1.00, 1.00, -0.79) · pinv, dc");
    assert_eq!(c.record_every, RecordEvery::Auto);
}

#[test]
fn a_bad_field_names_itself_in_the_clis_words() {
    let mut f = Fields::default();
    f.target[0] = "abc".into();
    let e = f.check().unwrap_err();
    assert_eq!(e.get(&Field::Target(0)).map(String::as_str), Some("--target 'abc' is not a number"));
    assert_eq!(e.len(), 1);
    let f = Fields { gamma: "0".into(), ..Fields::default() };
    assert_eq!(
        f.check().unwrap_err().get(&Field::Gamma).map(String::as_str),
        Some("--gamma 0 is out of range: expected a number in (0, 1]")
    );
    let f = Fields { steps: "3".into(), ..Fields::default() };
    assert!(f.check().unwrap_err()[&Field::Steps].contains("--steps"));
    let f = Fields { damping: "sometimes".into(), ..Fields::default() };
    assert!(f.check().unwrap_err()[&Field::Damping].starts_with("--damping 'sometimes': "));
    let f = Fields { record_every: "0".into(), ..Fields::default() };
    assert!(f.check().unwrap_err().contains_key(&Field::RecordEvery));
    let f = Fields { theta_step: "sometimes".into(), ..Fields::default() };
    assert!(f.check().unwrap_err()[&Field::ThetaStep].starts_with("--theta-step 'sometimes': "));
    let f = Fields { theta_step: "adaptive".into(), ..Fields::default() };
    assert!(f.check().unwrap().name.contains(" · θ-step adaptive"), "{}", f.check().unwrap().name);
    let f = Fields { q0: "0,0".into(), ..Fields::default() };
    assert!(f.check().unwrap_err()[&Field::Q0].contains("needs 5"));
}

#[test]
fn runs_are_checked_as_the_clis_algorithm_list() {
    let mut f = Fields::default();
    f.runs = [RunSlot::default(); RUN_SLOTS];
    assert!(f.check().unwrap_err()[&Field::Runs].contains("--algorithm"));
    f.runs[0] = RunSlot { name: Some(RunName::Dc), guard: true };
    f.runs[2] = RunSlot { name: Some(RunName::Pinv), guard: false };
    let c = f.check().unwrap();
    assert_eq!(c.request.algorithm.to_string(), "dc+guard,pinv");
    assert!(c.name.ends_with("· dc+guard, pinv"), "{}", c.name);
    f.runs[1] = RunSlot { name: Some(RunName::Dc), guard: true };
    assert!(f.check().unwrap_err()[&Field::Runs].contains("twice"));
}

#[test]
fn the_name_says_what_differs_and_a_new_system_brings_its_defaults() {
    let f = Fields { gamma: "0.05".into(), ..Fields::default() };
    assert!(f.check().unwrap().name.ends_with(" · γ 0.05"));
    let arm = Fields::default().with_system(SystemKey::Arm3);
    assert_eq!(arm.target.len(), 2);
    let c = arm.check().unwrap();
    assert!(c.name.starts_with("arm3 · target ("), "{}", c.name);
    assert_eq!(Fields::default().target_range(0), (0.0, 2.0));
    let (lo, hi) = arm.target_range(0);
    assert!((lo + 1.1).abs() < 1e-12 && hi == 2.0, "the arm's default x = -0.6 lies outside the box: {lo}..{hi}");
}

/// The agreement of the panel with the core's declaration: every planning parameter has a
/// label and a field, the panel's defaults are the declared defaults, and each text field
/// accepts the ends of the declared range and rejects what lies just outside, in the CLI's
/// words, under its own field.
#[test]
fn the_panel_agrees_with_the_parameter_declaration() {
    let base = Fields::default();
    let checked = base.check().unwrap().request;
    let info = registry::info(checked.system);
    for id in ParamId::of_scope(config::Scope::Plan) {
        let p = id.param();
        assert!(p.label.is_some(), "--{id} has no explorer label in the declaration");
        let expected = match id.default_value() {
            Value::Unset => match id {
                ParamId::Target => Value::Numbers(info.target.clone()),
                ParamId::Q0 => Value::Numbers(info.q0.clone()),
                ParamId::Horizon => Value::Number(info.horizon),
                _ => Value::Unset,
            },
            v => v,
        };
        assert_eq!(checked.get(id).unwrap_or(Value::Unset), expected, "--{id}: the panel's default");
        let mut f = base.clone();
        if f.text_mut(id).is_none() {
            continue;
        }
        let (inside, outside): (Vec<String>, Vec<String>) = match p.kind {
            Kind::Count(lo, hi) => {
                let out = [lo.checked_sub(1), hi.checked_add(1)].into_iter().flatten().map(|v| v.to_string());
                (vec![lo.max(1).to_string(), hi.min(1000).to_string()], out.collect())
            }
            Kind::Number(b) => {
                let below = if b.open_lo { b.lo } else { b.lo - b.lo.abs().max(1.0) };
                (vec![b.hi.to_string()], vec![below.to_string(), (b.hi * 2.0 + 1.0).to_string()])
            }
            _ => (vec![], vec![]),
        };
        for text in inside {
            *f.text_mut(id).unwrap() = text.clone();
            assert!(f.check().is_ok(), "--{id} {text} is inside the declared range: {:?}", f.check());
        }
        for text in outside {
            *f.text_mut(id).unwrap() = text.clone();
            let errors = f.check().unwrap_err();
            let message = &errors[&Field::of_param(id)];
            assert!(message.starts_with(&format!("--{} ", p.flag)), "--{id} {text}: {message}");
        }
    }
}

#[test]
fn the_run_list_is_the_inverse_registry() {
    let choices = run_choices();
    assert_eq!(choices[0], None);
    assert_eq!(choices[1..].iter().flatten().copied().collect::<Vec<_>>(), RunName::ALL.to_vec());
    assert!(choices.contains(&Some(endoplan_core::method::inverse::Algorithm::Transpose)));
}
