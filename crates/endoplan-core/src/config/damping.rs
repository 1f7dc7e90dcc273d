//! `--damping none|adaptive[:EPS:MU_MAX]|MU`, parsed into [`Damping`] by its `FromStr` and
//! checked against its ranges by [`check_damping`].

use std::fmt;
use std::str::FromStr;

use crate::config::defaults::Defaults;
use crate::config::error::{ConfigError, ParseError};
use crate::config::params::id::ParamId;
use crate::config::ranges::DAMPING_MAX;
use crate::method::inverse::Damping;

/// The accepted forms of `--damping`, in words.
pub fn damping_forms() -> String {
    format!(
        "none, adaptive, adaptive:EPS:MU_MAX with EPS in (0, 1] and MU_MAX in (0, {DAMPING_MAX:e}], or a number μ in [0, {DAMPING_MAX:e}]"
    )
}

/// Whether `d` is in range: a fixed μ in [0, DAMPING_MAX], an adaptive ε in (0, 1] and μ_max in
/// (0, DAMPING_MAX], all finite.
pub fn check_damping(d: Damping) -> Result<(), ConfigError> {
    let ok = match d {
        Damping::None => true,
        Damping::Fixed(mu) => mu.is_finite() && (0.0..=DAMPING_MAX).contains(&mu),
        Damping::Adaptive { epsilon, mu_max } => {
            epsilon.is_finite()
                && epsilon > 0.0
                && epsilon <= 1.0
                && mu_max.is_finite()
                && mu_max > 0.0
                && mu_max <= DAMPING_MAX
        }
    };
    if ok {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { flag: ParamId::Damping, value: d.to_string(), range: damping_forms() })
    }
}

impl FromStr for Damping {
    type Err = ParseError;

    /// `none` (μ = 0), `adaptive` (the rule with [`Defaults::ADAPTIVE_EPSILON`] and
    /// [`Defaults::ADAPTIVE_MU_MAX`]), `adaptive:EPS:MU_MAX`, or a fixed μ (0 is `none`).
    fn from_str(s: &str) -> Result<Self, ParseError> {
        let bad = || ParseError {
            problem: format!("'{}' is not none, adaptive or a damping factor", s.trim()),
            expected: damping_forms(),
        };
        let number = |t: &str| t.trim().parse::<f64>().map_err(|_| bad());
        let d = match s.trim() {
            "none" => Damping::None,
            "adaptive" => Damping::Adaptive { epsilon: Defaults::ADAPTIVE_EPSILON, mu_max: Defaults::ADAPTIVE_MU_MAX },
            t if t.starts_with("adaptive:") => match t["adaptive:".len()..].split(':').collect::<Vec<_>>().as_slice() {
                [e, m] => Damping::Adaptive { epsilon: number(e)?, mu_max: number(m)? },
                _ => return Err(bad()),
            },
            t => {
                let mu = number(t)?;
                if mu == 0.0 {
                    Damping::None
                } else {
                    Damping::Fixed(mu)
                }
            }
        };
        check_damping(d).map_err(|_| bad())?;
        Ok(d)
    }
}

impl fmt::Display for Damping {
    /// The form `FromStr` reads back: `none`, `adaptive:EPS:MU_MAX` or μ.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Damping::None => f.write_str("none"),
            Damping::Adaptive { epsilon, mu_max } => write!(f, "adaptive:{epsilon}:{mu_max}"),
            Damping::Fixed(mu) => write!(f, "{mu}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_parses_round_trips_and_refuses_what_is_out_of_range() {
        assert_eq!("none".parse(), Ok(Damping::None));
        assert_eq!("0".parse(), Ok(Damping::None));
        assert_eq!(" 0.5 ".parse(), Ok(Damping::Fixed(0.5)));
        let adaptive = Damping::Adaptive { epsilon: Defaults::ADAPTIVE_EPSILON, mu_max: Defaults::ADAPTIVE_MU_MAX };
        assert_eq!("adaptive".parse(), Ok(adaptive));
        assert_eq!("adaptive:0.1:2".parse(), Ok(Damping::Adaptive { epsilon: 0.1, mu_max: 2.0 }));
        for d in [Damping::None, Damping::Fixed(0.25), adaptive] {
            assert_eq!(d.to_string().parse(), Ok(d));
        }
        for bad in ["-0.1", "nan", "inf", "strong", "adaptive:0:1e-3", "adaptive:1e-2", "adaptive:2:1e-3", "1e7"] {
            let e = bad.parse::<Damping>().unwrap_err().to_string();
            assert!(e.contains("EPS in (0, 1]") && e.contains(bad.trim()), "{bad}: {e}");
        }
        assert!(check_damping(Damping::Fixed(f64::NAN)).is_err());
    }
}
