//! How each registered system is shown — the presentation the model does not hold: its curve
//! panels, the output coordinate drawn as a heading arrow, and its body ([`drawing`]).
//!
//! The table is keyed by the core's system registry: the registry's lines
//! ([`endoplan_core::for_each_system`]) declare one module here per system (this folder's file
//! of the same name as the core's) and build this crate's dispatch, [`with_system`], which hands
//! the work a system that implements [`Presentation`]. A registered system without an
//! implementation is therefore a compile error here, not a silent fallback; one without a body
//! of its own says so with [`drawing::PathOnly`].

pub mod drawing;

use endoplan_core::model::{ControlSystem, SpeedHooks};
use endoplan_core::systems::SystemKey;

use drawing::Drawing;

/// One curve panel of the recording: some state coordinates against t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePanel {
    /// The panel's name (its frame entity, e.g. `position`, `q4`).
    pub frame: &'static str,
    /// The title above the panel ("q4 = θ \[rad\]; poles at kπ").
    pub title: &'static str,
    /// The state coordinates drawn (indices into q; 1 to 3 curves, red, blue, yellow).
    pub coordinates: &'static [usize],
    /// Whether to mark the multiples of π (the ball's poles) and always include 0.
    pub marks_pi: bool,
}

/// How a system is shown in the recording.
pub trait Presentation<const N: usize, const M: usize, const R: usize>: ControlSystem<N, M, R> {
    /// The curve panels of state coordinates against t (1 to 3; the controls get the panel
    /// after them).
    fn panels(&self) -> &'static [CurvePanel];

    /// The output coordinate that is a heading angle, drawn as an arrow at the target.
    fn heading(&self) -> Option<usize>;

    /// The body: its parts and their poses ([`drawing::PathOnly`] for the path alone).
    fn drawing(&self) -> &dyn Drawing;
}

/// Generic work to do with the chosen system and its presentation: the core's
/// [`endoplan_core::systems::Visit`] with [`Presentation`] in the bound. [`with_system`] calls
/// `visit` with the system of the key.
pub trait Visit {
    /// What the work gives.
    type Output;
    /// Does the work with `sys`.
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static;
}

/// Declares the presentation modules of the registered systems and [`with_system`], from the
/// core's registry lines.
macro_rules! presentation_registry {
    ($($variant:ident => $key:literal, $module:ident :: $ty:ident;)*) => {
        $(pub mod $module;)*

        /// Runs `v` with the system `key` names (with its default parameters), as the core's
        /// `with_system` does, with its presentation.
        pub fn with_system<V: Visit>(key: SystemKey, v: V) -> V::Output {
            match key {
                $(SystemKey::$variant => v.visit(endoplan_core::systems::$module::$ty::default()),)*
            }
        }
    };
}

endoplan_core::for_each_system!(presentation_registry);

#[cfg(test)]
mod tests {
    use super::*;

    /// Every registered system has 1 to 3 panels of 1 to 3 of its state coordinates, a heading
    /// that is one of its outputs, and one pose per part of its body.
    #[test]
    fn every_registered_system_is_shown_consistently() {
        struct Check;
        impl Visit for Check {
            type Output = Result<(), String>;
            fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
            where
                S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
            {
                let panels = sys.panels();
                if !(1..=3).contains(&panels.len()) {
                    return Err(format!("{} panels", panels.len()));
                }
                for p in panels {
                    if !(1..=3).contains(&p.coordinates.len()) || p.coordinates.iter().any(|&c| c >= N) {
                        return Err(format!("panel {}: coordinates {:?} of {N}", p.frame, p.coordinates));
                    }
                }
                if sys.heading().is_some_and(|h| h >= R) {
                    return Err(format!("heading {:?} of {R} outputs", sys.heading()));
                }
                let d = sys.drawing();
                if d.parts().len() != d.poses(&[0.0; N]).len() {
                    return Err("not one pose per part".into());
                }
                Ok(())
            }
        }
        for &key in SystemKey::ALL {
            assert_eq!(with_system(key, Check), Ok(()), "{key}");
        }
    }
}
