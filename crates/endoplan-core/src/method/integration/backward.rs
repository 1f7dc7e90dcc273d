//! The backward pass: the discrete adjoint of RK4 over the last forward pass (see the parent
//! module's docs), giving J (3.3) and the requested extras — D (3.10) with ∫PᵀF⁻¹BᵀΛ dt (3.9),
//! W_F (3.5) and the barrier's ∇h — gathered per basis function φ_l.

use nalgebra::{DMatrix, SMatrix, SVector};

use super::{
    add_weighted_outer, all_finite, mobility_may_need_root, symmetrize_from_upper, BasisSums, Extras, IntegrationError,
    Integrator, B,
};
use crate::model::{SpeedHooks, WatchedSet};

/// What the backward pass accumulates at one time point before it is spread over the basis
/// functions φ(t) of that time: Σ g_iᵀB_i (for J), Σ g_iᵀB_iF_i⁻¹ (for ∫PᵀF⁻¹BᵀΛ), Σ μ_iᵀB_i
/// (for ∇h) and Σ h b_i F_i (for W_F).
#[derive(Clone, Copy)]
pub(super) struct TimeCoefficients<const M: usize, const R: usize> {
    j: SMatrix<f64, R, M>,
    jf: SMatrix<f64, R, M>,
    barrier: SMatrix<f64, 1, M>,
    inertia: SMatrix<f64, M, M>,
}

/// What the backward pass reads of one forward step j: its stage states, their G and controls.
pub(super) struct StepView<'a, const N: usize, const M: usize> {
    j: usize,
    h: f64,
    qs: &'a [SVector<f64, N>; 4],
    gs: &'a [SMatrix<f64, N, M>; 4],
    us: &'a [SVector<f64, M>; 4],
}

/// The backward pass's running state: the costate Λ, the barrier's costate μ, and the mobility
/// matrix accumulated so far.
pub(super) struct Costate<const N: usize, const R: usize> {
    /// Λᵀ (r × n): row form, each state coordinate's r entries contiguous.
    lam: SMatrix<f64, R, N>,
    /// μᵀ.
    mu: SMatrix<f64, 1, N>,
    d: SMatrix<f64, R, R>,
}

impl<const M: usize, const R: usize> TimeCoefficients<M, R> {
    pub(super) fn zero() -> Self {
        Self { j: SMatrix::zeros(), jf: SMatrix::zeros(), barrier: SMatrix::zeros(), inertia: SMatrix::zeros() }
    }
}

impl<const N: usize, const M: usize, const R: usize> Integrator<N, M, R> {
    /// The backward pass over the last forward pass: the discrete adjoint of RK4 (see the
    /// module docs), giving J and the requested extras.
    pub fn backward<S: SpeedHooks<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        extras: Extras,
    ) -> Result<(), IntegrationError> {
        self.jacobian.fill(0.0);
        self.jacobian_f.fill(0.0);
        self.metric.fill(0.0);
        self.barrier_gradient.fill(0.0);
        self.mobility_root = None;
        let watched = extras.barrier_gradient && sys.watch().is_some();
        // One instance of the pass per combination of extras, so that the step loop carries
        // only what is asked for.
        match (extras.mobility, extras.control_metric, watched) {
            (false, false, false) => self.backward_dispatch::<S, false, false, false>(sys),
            (true, false, false) => self.backward_dispatch::<S, true, false, false>(sys),
            (false, true, false) => self.backward_dispatch::<S, false, true, false>(sys),
            (true, true, false) => self.backward_dispatch::<S, true, true, false>(sys),
            (false, false, true) => self.backward_dispatch::<S, false, false, true>(sys),
            (true, false, true) => self.backward_dispatch::<S, true, false, true>(sys),
            (false, true, true) => self.backward_dispatch::<S, false, true, true>(sys),
            (true, true, true) => self.backward_dispatch::<S, true, true, true>(sys),
        }?;
        if extras.control_metric {
            symmetrize_from_upper(&mut self.metric);
        }
        let finite = self.jacobian.iter().all(|v| v.is_finite())
            && (!extras.mobility
                || (self.jacobian_f.iter().all(|v| v.is_finite()) && self.mobility.iter().all(|v| v.is_finite())))
            && (!extras.control_metric || self.metric.iter().all(|v| v.is_finite()))
            && (!extras.barrier_gradient || self.barrier_gradient.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(IntegrationError::NonFinite { t: self.basis.horizon });
        }
        Ok(())
    }

    /// [`Self::backward_with`], compiled for AVX2 as well and run so where the CPU has it (the
    /// same IEEE operations in the same order, so the same results, on wider registers).
    fn backward_dispatch<S, const DC: bool, const WF: bool, const BAR: bool>(
        &mut self,
        sys: &S,
    ) -> Result<(), IntegrationError>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked on the line above.
            return unsafe { self.backward_with_avx2::<S, DC, WF, BAR>(sys) };
        }
        self.backward_with::<S, DC, WF, BAR>(sys)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn backward_with_avx2<S, const DC: bool, const WF: bool, const BAR: bool>(
        &mut self,
        sys: &S,
    ) -> Result<(), IntegrationError>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        self.backward_with::<S, DC, WF, BAR>(sys)
    }

    /// The backward pass with D and ∫PᵀF⁻¹BᵀΛ (`DC`), W_F (`WF`) and ∇h (`BAR`, the barrier's
    /// costate) or without them. The basis sums are gathered per basis function φ_l and written
    /// into J, ∫PᵀF⁻¹BᵀΛ and ∇h at the end.
    #[inline(always)]
    pub(super) fn backward_with<S, const DC: bool, const WF: bool, const BAR: bool>(
        &mut self,
        sys: &S,
    ) -> Result<(), IntegrationError>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let h = self.dt();
        let p = self.basis.per_control();
        self.sums.clear();
        self.sums.resize(p, BasisSums::zero());
        let q_end = self.trajectory[self.steps];
        let mut co = Costate::<N, R> { lam: sys.c(&q_end), mu: SMatrix::zeros(), d: SMatrix::zeros() };
        // The coefficients of node j + 1 (its stage-1 share from step j + 1 is already in).
        let mut node = TimeCoefficients::<M, R>::zero();
        for j in (0..self.steps).rev() {
            let (mut first, mut mid) = (TimeCoefficients::zero(), TimeCoefficients::zero());
            self.backward_step::<S, DC, WF, BAR>(sys, j, &mut co, [&mut first, &mut mid, &mut node])?;
            let (nodes, mids) = (&self.phi_nodes[(j + 1) * p..(j + 2) * p], &self.phi_mid[j * p..(j + 1) * p]);
            spread::<M, R, DC, WF, BAR>(&mut self.sums, &mut self.metric, &node, nodes);
            spread::<M, R, DC, WF, BAR>(&mut self.sums, &mut self.metric, &mid, mids);
            node = first;
            if !all_finite(co.lam.as_slice()) || (BAR && !all_finite(co.mu.as_slice())) {
                return Err(IntegrationError::NonFinite { t: j as f64 * h });
            }
        }
        spread::<M, R, DC, WF, BAR>(&mut self.sums, &mut self.metric, &node, &self.phi_nodes[..p]);
        // Column c·p + l of J is Σ_t coef_t[:, c] φ_l(t).
        for (l, sum) in self.sums.iter().enumerate() {
            for c in 0..M {
                for r in 0..R {
                    self.jacobian[(r, c * p + l)] = sum.j[(r, c)];
                    if DC {
                        self.jacobian_f[(r, c * p + l)] = sum.jf[(r, c)];
                    }
                }
                if BAR {
                    self.barrier_gradient[c * p + l] = sum.barrier[(0, c)];
                }
            }
        }
        if DC {
            // The end point itself must be a sample where F is invertible too.
            if sys.inertia_inverse(&q_end, &self.g_end).is_none() {
                let detail = sys.describe_singular_inertia(&q_end);
                return Err(IntegrationError::SingularInertia { t: self.basis.horizon, detail });
            }
            self.mobility = (co.d + co.d.transpose()) * 0.5;
            if mobility_may_need_root(&self.mobility) {
                // Only a fallback: where it cannot be formed, the Cholesky path reports as before.
                self.mobility_root = self.compute_mobility_root(sys).ok();
            }
        }
        Ok(())
    }

    /// One step j of the backward pass, last stage first: g_4 = h b_4 Λ',
    /// g_i = h b_i Λ' + h a_{i+1,i} z_{i+1}, z_i = A_iᵀ g_i, Λ = Λ' + Σ z_i (and the same for the
    /// barrier's costate μ with the running cost's source h b_i ∇log m²). Each stage's share
    /// goes to the coefficients of its time point: `targets` = [node j, midpoint, node j + 1].
    #[inline(always)]
    fn backward_step<S, const DC: bool, const WF: bool, const BAR: bool>(
        &self,
        sys: &S,
        j: usize,
        co: &mut Costate<N, R>,
        targets: [&mut TimeCoefficients<M, R>; 3],
    ) -> Result<(), IntegrationError>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let h = self.dt();
        let us = [self.controls[j], self.mid_controls[j], self.mid_controls[j], self.controls[j + 1]];
        let step = StepView { j, h, qs: &self.stages[j], gs: &self.stage_g[j], us: &us };
        let next = (co.lam, co.mu);
        let mut z = (SMatrix::<f64, R, N>::zeros(), SMatrix::<f64, 1, N>::zeros());
        let [first, mid, node] = targets;
        // The four stages, last first, written out so that each one's constants are known.
        self.backward_stage::<S, DC, WF, BAR>(sys, &step, 3, next, &mut z, co, node)?;
        self.backward_stage::<S, DC, WF, BAR>(sys, &step, 2, next, &mut z, co, mid)?;
        self.backward_stage::<S, DC, WF, BAR>(sys, &step, 1, next, &mut z, co, mid)?;
        self.backward_stage::<S, DC, WF, BAR>(sys, &step, 0, next, &mut z, co, first)
    }

    /// Stage i of a backward step: g_i = h b_i Λ' + h a_{i+1,i} z_{i+1} from Λ' = `next`, then
    /// z_i = A_iᵀ g_i into `z` and Λ += z_i (and the same for μ), and the stage's share of the
    /// coefficients into `target`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn backward_stage<S, const DC: bool, const WF: bool, const BAR: bool>(
        &self,
        sys: &S,
        step: &StepView<'_, N, M>,
        i: usize,
        (lam_next, mu_next): (SMatrix<f64, R, N>, SMatrix<f64, 1, N>),
        (z, zm): &mut (SMatrix<f64, R, N>, SMatrix<f64, 1, N>),
        co: &mut Costate<N, R>,
        target: &mut TimeCoefficients<M, R>,
    ) -> Result<(), IntegrationError>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let h = step.h;
        let w = h * B[i];
        let coupling = [0.5, 0.5, 1.0, 0.0][i] * h; // how Q_{i+1} depends on k_i
        let (qi, b, ui) = (&step.qs[i], &step.gs[i], &step.us[i]);
        let g = if i == 3 { w * lam_next } else { w * lam_next + coupling * *z };
        *z = sys.costate_times_a(qi, b, ui, &g);
        co.lam += *z;
        let gb = sys.costate_times_g(b, &g);
        target.j += gb;
        if BAR {
            let gm = if i == 3 { w * mu_next } else { w * mu_next + coupling * *zm };
            *zm = sys.costate_times_a(qi, b, ui, &gm);
            let (m, grad_m) = match sys.watched() {
                Some(w) => w.margin_given_g(qi, b),
                None => (f64::INFINITY, SVector::zeros()),
            };
            if m == 0.0 {
                let t = (step.j as f64 + [0.0, 0.5, 0.5, 1.0][i]) * h;
                return Err(IntegrationError::OnWatchedSet { t, what: sys.watch().map_or("set", |w| w.name) });
            }
            // ∇ log m² = 2∇m/m.
            *zm += grad_m.transpose() * (w * 2.0 / m);
            co.mu += *zm;
            target.barrier += sys.costate_times_g(b, &gm);
        }
        if DC {
            let Some(f_inv) = sys.inertia_inverse(qi, b) else {
                return Err(self.first_singular_inertia(sys, step.j, i));
            };
            let gbf = gb * f_inv;
            target.jf += gbf;
            co.d += (gbf * gb.transpose()) * (1.0 / w);
        }
        if WF {
            target.inertia += sys.inertia_given_g(qi, b) * w;
        }
        Ok(())
    }

    /// The earliest stage of the last forward pass where F is singular, as the error to report
    /// (the backward pass meets the singular samples latest first); stage `i` of step `j` is one.
    #[cold]
    pub(super) fn first_singular_inertia<S: SpeedHooks<N, M, R> + ?Sized>(
        &self,
        sys: &S,
        j: usize,
        i: usize,
    ) -> IntegrationError {
        let h = self.dt();
        let (j, i) = (0..self.steps)
            .flat_map(|j| (0..4).map(move |i| (j, i)))
            .find(|&(j, i)| sys.inertia_inverse(&self.stages[j][i], &self.stage_g[j][i]).is_none())
            .unwrap_or((j, i));
        let q = &self.stages[j][i];
        IntegrationError::SingularInertia {
            t: (j as f64 + [0.0, 0.5, 0.5, 1.0][i]) * h,
            detail: sys.describe_singular_inertia(q),
        }
    }
}

/// Adds one time point's coefficients times φ(t) into the basis sums (and its weighted F times
/// φφᵀ into W_F's upper triangle): the sum of basis function l gets coef.j φ_l, and so on.
#[inline]
fn spread<const M: usize, const R: usize, const DC: bool, const WF: bool, const BAR: bool>(
    sums: &mut [BasisSums<M, R>],
    metric: &mut DMatrix<f64>,
    coef: &TimeCoefficients<M, R>,
    phi: &[f64],
) {
    for (sum, &f) in sums.iter_mut().zip(phi) {
        sum.j += coef.j * f;
        if DC {
            sum.jf += coef.jf * f;
        }
        if BAR {
            sum.barrier += coef.barrier * f;
        }
    }
    if WF {
        add_weighted_outer::<M>(metric, &coef.inertia, phi, phi.len());
    }
}
