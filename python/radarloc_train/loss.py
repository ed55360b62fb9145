"""The paper's geometry-aware loss with Kendall's learned weighting, as
`radarloc-host/src/train/loss.rs` computes it:

    h(P, P̂) = ‖p − p̂‖₁·e^{−β} + β + ‖log q − log q̂‖₁·e^{−γ} + γ

on global poses (L_gp) and on the relative poses between consecutive scans
of a sample (L_rp, its own β, γ); L_total = L_gp + L_rp. Translation is the
normalized one, the L1 norms are means over the batch.

Two additions, both off by default so that the plain paper loss stays one
flag away:

- `hemisphere`: the rotation term takes, per scan, the smaller of the L1
  distances to log q and to log(−q) (the same rotation). The dataset fixes
  q₀ ≥ 0, so a car heading south (yaw ≈ ±180°) has targets that jump
  between ≈ ±π/2 on the z axis with noise; a regression to either is the
  right rotation.
- `rel_log_weight_min`: a floor on β_rel and γ_rel. Consecutive scans are
  nearly identical, so the relative errors are small and the learned
  weights of L_rp grow without bound (e^{−β} → ∞), which collapsed training
  from scratch in burn; bounding them keeps L_rp a regularizer.
"""

from __future__ import annotations

import torch
from torch import nn


class GeometryAwareLoss(nn.Module):
    def __init__(self, beta0: float = 0.0, gamma0: float = -3.0):
        super().__init__()
        self.beta = nn.Parameter(torch.tensor(beta0))
        self.gamma = nn.Parameter(torch.tensor(gamma0))
        self.beta_rel = nn.Parameter(torch.tensor(beta0))
        self.gamma_rel = nn.Parameter(torch.tensor(gamma0))

    @staticmethod
    def _h(dp: torch.Tensor, dq: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
        return dp.mean() * torch.exp(-beta) + beta + dq.mean() * torch.exp(-gamma) + gamma

    def forward(
        self,
        p_hat: torch.Tensor,
        q_hat: torch.Tensor,
        p: torch.Tensor,
        q: torch.Tensor,
        q_alt: torch.Tensor,
        scans_per_sample: int,
        geometric: bool,
        hemisphere: bool,
        rel_log_weight_min: float | None = None,
    ) -> torch.Tensor:
        """`p_hat`, `q_hat`, `p`, `q`, `q_alt` `[B·n, 3]` (n = scans per
        sample, consecutive rows of one sample); `q_alt` is log(−q)."""
        dp = (p - p_hat).abs().sum(1)
        dq = (q - q_hat).abs().sum(1)
        if hemisphere:
            dq = torch.minimum(dq, (q_alt - q_hat).abs().sum(1))
        loss = self._h(dp, dq, self.beta, self.gamma)
        n = scans_per_sample
        if not geometric or n < 2:
            return loss

        def rel(x: torch.Tensor) -> torch.Tensor:
            g = x.reshape(-1, n, x.shape[1])
            return (g[:, 1:] - g[:, :-1]).reshape(-1, x.shape[1])

        # The relative rotation target uses the hemisphere the global term
        # matched for each scan, so a flip between two scans is not a motion.
        if hemisphere:
            use_alt = ((q_alt - q_hat).abs().sum(1) < (q - q_hat).abs().sum(1)).unsqueeze(1)
            q = torch.where(use_alt, q_alt, q)
        drp = (rel(p) - rel(p_hat)).abs().sum(1)
        drq = (rel(q) - rel(q_hat)).abs().sum(1)
        beta_rel, gamma_rel = self.beta_rel, self.gamma_rel
        if rel_log_weight_min is not None:
            beta_rel = beta_rel.clamp(min=rel_log_weight_min)
            gamma_rel = gamma_rel.clamp(min=rel_log_weight_min)
        return loss + self._h(drp, drq, beta_rel, gamma_rel)
