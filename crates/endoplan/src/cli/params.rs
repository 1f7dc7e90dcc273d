//! The command line's parameter flags, derived from the core's declaration
//! ([`endoplan_core::config::params`]): one clap argument per declared parameter, with its
//! flag, placeholder, help (what it is, its range, its default) and, for a word, its choices;
//! the values read back into the core's [`Request`] and [`ProblemSet`] by id. Nothing here
//! names a parameter: a new one in the declaration is a new flag.

use std::ffi::OsStr;

use clap::builder::{PossibleValue, TypedValueParser};
use clap::parser::ValueSource;
use clap::{ArgAction, ArgMatches, Args, FromArgMatches};
use endoplan_core::config::params::{params, Kind, Param};
use endoplan_core::config::{ParamId, Request, Scope, Value};
use endoplan_core::sweep::ProblemSet;

/// The parser of one parameter's flag: the declaration's [`Param::parse`] (counts with their
/// range, numbers, lists, `on`/`off`, words as text), its message as the error.
#[derive(Debug, Clone, Copy)]
pub struct ParamParser(pub ParamId);

impl TypedValueParser for ParamParser {
    type Value = Value;

    fn parse_ref(&self, cmd: &clap::Command, _: Option<&clap::Arg>, value: &OsStr) -> Result<Value, clap::Error> {
        self.0.param().parse(&value.to_string_lossy()).map_err(|e| invalid(e).with_cmd(cmd))
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        match self.0.param().kind {
            Kind::Word(words) => Some(Box::new(words.iter().map(PossibleValue::new))),
            Kind::OnOff => Some(Box::new(["on", "off"].into_iter().map(PossibleValue::new))),
            _ => None,
        }
    }
}

/// A value the core refused, as clap's error (one line: the core's message).
fn invalid(e: impl std::fmt::Display) -> clap::Error {
    clap::Error::raw(clap::error::ErrorKind::ValueValidation, format!("{e}\n"))
}

/// The clap argument of `p`: `--FLAG VALUE` (a [`Kind::Switch`] takes no value). Numbers,
/// lists and the forms that may start with a minus take values starting with `-`.
pub fn arg(p: &'static Param) -> clap::Arg {
    let a = clap::Arg::new(p.name).long(p.flag).help(p.help_line());
    if let Kind::Switch = p.kind {
        return a.action(ArgAction::SetTrue).num_args(0);
    }
    let hyphen = matches!(p.kind, Kind::Count(..) | Kind::Number(_) | Kind::List(..))
        || matches!(p.id, ParamId::Damping | ParamId::Grid | ParamId::Box);
    a.action(ArgAction::Set).value_name(p.value_name).value_parser(ParamParser(p.id)).allow_hyphen_values(hyphen)
}

/// `cmd` with the arguments of every parameter of `scope`, in declaration order.
pub fn augment(cmd: clap::Command, scope: Scope) -> clap::Command {
    params().iter().filter(|p| p.scope == scope).fold(cmd, |cmd, p| cmd.arg(arg(p)))
}

/// The values given on the command line for the parameters of `scope`, in declaration order.
pub fn given(m: &ArgMatches, scope: Scope) -> Vec<(ParamId, Value)> {
    params()
        .iter()
        .filter(|p| p.scope == scope)
        .filter_map(|p| match p.kind {
            Kind::Switch => m.get_flag(p.name).then_some((p.id, Value::Bool(true))),
            _ => m.get_one::<Value>(p.name).map(|v| (p.id, v.clone())),
        })
        .collect()
}

/// One note for each parameter set on the command line (`m`) that changes nothing in `request`
/// ([`Request::inert`]): "note: --pole-kappa 5 has no effect: no run is guarded (…)".
pub fn inert_notes(m: &ArgMatches, request: &Request) -> Vec<String> {
    request
        .inert()
        .into_iter()
        .filter(|id| m.value_source(id.param().name) == Some(ValueSource::CommandLine))
        .map(|id| {
            let p = id.param();
            let why = match id {
                ParamId::PoleKappa => "no run is guarded (--pole-guard on, or RUN+guard in --algorithm)".to_string(),
                _ => format!("no run of --algorithm is '{}', whose inverse it chooses", p.flag),
            };
            let value = request.get(id).map(|v| format!(" {v}")).unwrap_or_default();
            format!("note: --{}{value} has no effect: {why}", p.flag)
        })
        .collect()
}

/// The planning problem and the algorithm's settings: every planning parameter of the
/// declaration (defaults: the paper's Section 4).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanArgs {
    /// The request of the flags (the core's defaults for those not given).
    pub request: Request,
}

impl PlanArgs {
    /// The planning request of these flags.
    pub fn request(&self) -> Request {
        self.request.clone()
    }
}

impl FromArgMatches for PlanArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut args = Self::default();
        args.update_from_arg_matches(m)?;
        Ok(args)
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        for (id, v) in given(m, Scope::Plan) {
            self.request.set(id, v).map_err(invalid)?;
        }
        Ok(())
    }
}

impl Args for PlanArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        augment(cmd, Scope::Plan)
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        augment(cmd, Scope::Plan)
    }
}

/// A sweep's problems: every planning parameter and every sweep parameter of the declaration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProblemArgs {
    /// The problem set of the flags (the core's defaults for those not given).
    pub set: ProblemSet,
}

impl FromArgMatches for ProblemArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut args = Self::default();
        args.update_from_arg_matches(m)?;
        Ok(args)
    }

    /// The planning parameters first: a grid or box is read over the system's coordinates.
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        for (id, v) in given(m, Scope::Plan).into_iter().chain(given(m, Scope::Sweep)) {
            self.set.set(id, v).map_err(invalid)?;
        }
        Ok(())
    }
}

impl Args for ProblemArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        augment(augment(cmd, Scope::Plan), Scope::Sweep)
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}
