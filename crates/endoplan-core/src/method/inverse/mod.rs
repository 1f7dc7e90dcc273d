//! The inverses J# of the planner's flow (3.4), one file each, behind the trait [`Inverse`]
//! ([`interface`]), on the shared J# = XΓ⁻¹ machinery with damping ([`machinery`], and from the
//! square-root form of D [`sqrt`]), each registered by one line of the `registry!` below, which
//! declares its module and gives it its [`Algorithm`] variant and its run word.
//!
//! Adding an inverse is one new file in this folder (a unit struct with its `INFO` and
//! `impl Inverse`) and one line in the `registry!` below: `--algorithm`, the JSON names and
//! `endoplan merge`, the tables, the explorer's list and the check of `docs/cli.md` read the
//! registry. The families' variants (`--pinv`, `--dc`) are [`crate::method::algorithm`]'s.

pub mod interface;
pub mod machinery;
pub mod sqrt;

pub use dc_projected::projected_dc_inverse;
pub use interface::{Info, Inverse, NullSpaceMetric, Quantities, Sharp, Singular};
pub use machinery::{damping_factor, from_factors, weighted_right_inverse, Damping, RightInverse, Weight};

/// Generates the inverses' module declarations and [`Algorithm`] (one variant per line) with
/// its run words, names and inverses.
macro_rules! registry {
    ($($variant:ident => $word:literal, $module:ident :: $ty:ident;)*) => {
        $(pub mod $module;)*

        /// A registered inverse, as its run word in `--algorithm` names it.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Algorithm {
            $(
                #[doc = concat!("`", $word, "`: see [`", stringify!($module), "`].")]
                $variant,
            )*
        }

        impl Algorithm {
            /// Every registered inverse, in the registry's order.
            pub const ALL: [Algorithm; [$($word),*].len()] = [$(Algorithm::$variant),*];

            /// Its run word, as `--algorithm` spells it ("pinv", "dc-restricted", …).
            pub const fn as_str(self) -> &'static str {
                match self {
                    $(Algorithm::$variant => $word,)*
                }
            }

            /// Its names: family and variant (the JSON's), label and summary.
            pub const fn info(self) -> &'static Info {
                match self {
                    $(Algorithm::$variant => &$module::$ty::INFO,)*
                }
            }

            /// The inverse.
            pub fn inverse(self) -> &'static dyn Inverse {
                match self {
                    $(Algorithm::$variant => &$module::$ty,)*
                }
            }
        }
    };
}

// The registry: one line per inverse — its `Algorithm` variant, its run word in `--algorithm`,
// and its module (this folder's file) with its type. The members of a family (`pinv`, `dc`)
// stand together, the one whose run word is the family's name first.
registry! {
    Pinv => "pinv", pinv_l2::PinvL2;
    PinvEuclidean => "pinv-euclidean", pinv_euclidean::PinvEuclidean;
    Dc => "dc", dc_projected::DcProjected;
    DcRestricted => "dc-restricted", dc_restricted::DcRestricted;
    Transpose => "transpose", transpose::Transpose;
}

#[cfg(test)]
mod tests;
