//! General numerical kernels below the model: sine and cosine for the hot loops ([`trig`]),
//! symmetric positive definite factorisations and inverses ([`spd`]), norms ([`norm`]), rounding
//! ([`round`]).

pub mod norm;
pub mod round;
pub mod spd;
pub mod trig;
