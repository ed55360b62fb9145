//! The paper's geometry-aware loss (Kendall's learned weighting):
//! h(P, P̂) = ‖p − p̂‖₁·e^{−β} + β + ‖log q − log q̂‖₁·e^{−γ} + γ, on global
//! poses (L_gp) and on relative poses between consecutive scans of a sample
//! (L_rp, its own β, γ).

use burn::module::{Module, Param};
use burn::prelude::*;

/// The learnable weights of the loss.
#[derive(Module, Debug)]
pub struct LossWeights {
    /// β of the global term.
    pub beta: Param<Tensor<1>>,
    /// γ of the global term.
    pub gamma: Param<Tensor<1>>,
    /// β of the relative term.
    pub beta_rel: Param<Tensor<1>>,
    /// γ of the relative term.
    pub gamma_rel: Param<Tensor<1>>,
}

impl LossWeights {
    /// β = 0, γ = −3 for both terms (the paper's initialization).
    pub fn new(device: &Device) -> Self {
        let s =
            |v: f32| Param::from_tensor(Tensor::from_data(TensorData::new(vec![v], [1]), device));
        Self {
            beta: s(0.0),
            gamma: s(-3.0),
            beta_rel: s(0.0),
            gamma_rel: s(-3.0),
        }
    }

    /// (β, γ) of the global term as numbers.
    pub fn values(&self) -> [f32; 4] {
        let v = |p: &Param<Tensor<1>>| p.val().into_scalar::<f32>();
        [
            v(&self.beta),
            v(&self.gamma),
            v(&self.beta_rel),
            v(&self.gamma_rel),
        ]
    }
}

fn h(
    p: Tensor<2>,
    p_hat: Tensor<2>,
    q: Tensor<2>,
    q_hat: Tensor<2>,
    beta: Tensor<1>,
    gamma: Tensor<1>,
) -> Tensor<1> {
    let lp = (p - p_hat).abs().sum_dim(1).mean();
    let lq = (q - q_hat).abs().sum_dim(1).mean();
    lp * beta.clone().neg().exp() + beta + lq * gamma.clone().neg().exp() + gamma
}

/// Consecutive differences within groups of `n` rows: `[B·n, 3]` → `[B·(n−1), 3]`.
fn relative(x: Tensor<2>, n: usize) -> Tensor<2> {
    let [rows, c] = x.dims();
    let b = rows / n;
    let g: Tensor<3> = x.reshape([b, n, c]);
    let d = g.clone().narrow(1, 1, n - 1) - g.narrow(1, 0, n - 1);
    d.reshape([b * (n - 1), c])
}

/// L_total = L_gp + L_rp (or L_gp alone with `geometric` false), for
/// predictions and targets of `B` samples of `n` consecutive scans each.
#[allow(clippy::too_many_arguments)]
pub fn total_loss(
    w: &LossWeights,
    p_hat: Tensor<2>,
    q_hat: Tensor<2>,
    p: Tensor<2>,
    q: Tensor<2>,
    n: usize,
    geometric: bool,
) -> Tensor<1> {
    let global = h(
        p.clone(),
        p_hat.clone(),
        q.clone(),
        q_hat.clone(),
        w.beta.val(),
        w.gamma.val(),
    );
    if !geometric || n < 2 {
        return global;
    }
    let rel = h(
        relative(p, n),
        relative(p_hat, n),
        relative(q, n),
        relative(q_hat, n),
        w.beta_rel.val(),
        w.gamma_rel.val(),
    );
    global + rel
}
