//! Why a value a user gave is not acceptable.

use thiserror::Error;

use crate::config::params::id::ParamId;

/// A value the user gave is not acceptable; every variant names its parameter by id (the
/// message writes its CLI flag).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ConfigError {
    /// A number outside its range (or not finite).
    #[error("--{flag} {value} is out of range: expected {range}")]
    OutOfRange {
        /// The parameter.
        flag: ParamId,
        /// The value as given.
        value: String,
        /// The accepted range in words.
        range: String,
    },
    /// A list or word that is not one of the accepted ones.
    #[error("--{flag} '{value}': {problem}; expected {expected}")]
    BadValue {
        /// The parameter.
        flag: ParamId,
        /// The value as given.
        value: String,
        /// What is wrong with it.
        problem: String,
        /// The accepted form.
        expected: String,
    },
    /// A word or form its type does not read (the type's message says what it expected).
    #[error("--{flag} '{value}': {problem}")]
    Unparsed {
        /// The parameter.
        flag: ParamId,
        /// The value as given.
        value: String,
        /// The type's message.
        problem: String,
    },
    /// A list of the wrong length.
    #[error("--{flag} needs {expected} comma-separated numbers{what}, got {got}")]
    WrongLength {
        /// The parameter.
        flag: ParamId,
        /// For which system and what the numbers are (" for --system ball: (x, y, ψ)"), or "".
        what: String,
        /// How many were given.
        got: usize,
        /// How many are needed.
        expected: usize,
    },
    /// A value of the wrong shape (text for a number, a number for a list).
    #[error("--{flag}: expected {expected}, got {got}")]
    WrongType {
        /// The parameter.
        flag: ParamId,
        /// The shape it takes ("a number").
        expected: &'static str,
        /// The shape given ("a text").
        got: &'static str,
    },
    /// A parameter the value it was given to does not hold (a sweep's `--grid` for a single plan).
    #[error("--{flag} is not a parameter of {holder}")]
    NotHeld {
        /// The parameter.
        flag: ParamId,
        /// What it was given to ("a single plan").
        holder: &'static str,
    },
}

impl ConfigError {
    /// The parameter the error is about.
    pub fn flag(&self) -> ParamId {
        match self {
            ConfigError::OutOfRange { flag, .. }
            | ConfigError::BadValue { flag, .. }
            | ConfigError::Unparsed { flag, .. }
            | ConfigError::WrongLength { flag, .. }
            | ConfigError::WrongType { flag, .. }
            | ConfigError::NotHeld { flag, .. } => *flag,
        }
    }
}

/// A word or list that does not parse (the flag is named by whoever parsed it: clap writes
/// "invalid value 'X' for '--flag': …").
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{problem}; expected {expected}")]
pub struct ParseError {
    /// What is wrong with the value.
    pub problem: String,
    /// The accepted form.
    pub expected: String,
}
