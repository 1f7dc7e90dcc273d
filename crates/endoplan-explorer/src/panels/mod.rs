//! The control panel's tabs, one file each behind the [`Panel`] trait (as egui's demo apps
//! do): a panel draws from the controller's state and hands back [`Action`]s, which the window
//! ([`crate::app`]) carries out. A new panel is one file here and one line in [`tabs!`].

pub mod interface;
pub mod pad;
pub mod shortcuts;
pub mod widgets;

pub use interface::{Action, Panel, View};

/// The tabs: each line is a variant of [`Tab`], the file (module) of its panel with the
/// panel's type (built by `Default`), and the tab's title.
macro_rules! tabs {
    ($($variant:ident => $module:ident :: $panel:ident, $title:literal;)*) => {
        $(pub mod $module;)*

        /// The panel's tabs.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Tab {
            $(#[doc = $title] $variant,)*
        }

        impl Tab {
            /// Every tab, in the order shown.
            pub const ALL: &'static [Tab] = &[$(Tab::$variant),*];

            /// The tab's title (its button).
            pub fn title(self) -> &'static str {
                match self {
                    $(Tab::$variant => $title,)*
                }
            }

            /// A new panel of this tab.
            pub fn panel(self) -> Box<dyn Panel> {
                match self {
                    $(Tab::$variant => Box::new($module::$panel::default()),)*
                }
            }
        }
    };
}

tabs! {
    Plan => single::SinglePlan, "single plan";
    Files => round_trip::RoundTrip, "files & history";
    Sweep => sweep::SweepPanel, "sweep";
}
