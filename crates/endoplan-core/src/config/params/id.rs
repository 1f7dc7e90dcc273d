//! The ids of the declared parameters ([`ParamId`]), in declaration order: one variant per entry
//! of [`super::table`] (the table's length is `ParamId::ALL.len()`, and a test checks the order).

/// A declared parameter (its declaration: [`ParamId::param`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ParamId {
    /// `--system`: the system.
    System,
    /// `--algorithm`: the runs side by side.
    Algorithm,
    /// `--pole-guard`: the pole guard for every run.
    PoleGuard,
    /// `--pole-kappa`: the gain κ of the guard's barrier.
    PoleKappa,
    /// `--damping`: damped least squares.
    Damping,
    /// `--target`: y_d.
    Target,
    /// `--q0`: the initial state.
    Q0,
    /// `--horizon`: T.
    Horizon,
    /// `--harmonics`: h.
    Harmonics,
    /// `--steps`: N.
    Steps,
    /// `--gamma`: γ.
    Gamma,
    /// `--tol`: the tolerance.
    Tol,
    /// `--max-iter`: the iteration cap.
    MaxIter,
    /// `--pinv`: the pseudoinverse's metric.
    Pinv,
    /// `--dc`: the DC inverse's form.
    Dc,
    /// `--lambda0`: λ0.
    Lambda0,
    /// `--theta-step`: how θ is stepped.
    ThetaStep,
    /// `--check-resolution`: solve each run a second time at a tighter setting and compare.
    CheckResolution,
    /// `sweep --grid`: a grid of targets.
    Grid,
    /// `sweep --random`: random targets.
    Random,
    /// `sweep --seed`: the random targets' seed.
    Seed,
    /// `sweep --box`: the random targets' box.
    Box,
    /// `sweep --horizons`: the horizons.
    Horizons,
    /// `sweep --threads`: worker threads.
    Threads,
    /// `sweep --shard`: one shard of the problems.
    Shard,
}

impl ParamId {
    /// Every parameter, in declaration order.
    pub const ALL: &'static [ParamId] = &[
        ParamId::System,
        ParamId::Algorithm,
        ParamId::PoleGuard,
        ParamId::PoleKappa,
        ParamId::Damping,
        ParamId::Target,
        ParamId::Q0,
        ParamId::Horizon,
        ParamId::Harmonics,
        ParamId::Steps,
        ParamId::Gamma,
        ParamId::Tol,
        ParamId::MaxIter,
        ParamId::Pinv,
        ParamId::Dc,
        ParamId::Lambda0,
        ParamId::ThetaStep,
        ParamId::CheckResolution,
        ParamId::Grid,
        ParamId::Random,
        ParamId::Seed,
        ParamId::Box,
        ParamId::Horizons,
        ParamId::Threads,
        ParamId::Shard,
    ];
}
