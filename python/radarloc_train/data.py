"""Training data: the files `radarloc export-inputs` writes (one safetensors
file per sequence: `images` u8 [N, W, W] from the core's own front end,
`position` f64 [N, 3] northing/easting/down, `log_q` f64 [N, 3],
`timestamps` i64 [N]), and the pose arithmetic of `radarloc-host/src/pose.rs`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file


@dataclass
class Sequence:
    name: str
    images: np.ndarray  # u8 [N, W, W]
    position: np.ndarray  # f64 [N, 3]
    log_q: np.ndarray  # f64 [N, 3]
    timestamps: np.ndarray  # i64 [N]

    def __len__(self) -> int:
        return len(self.images)


def load_sequence(folder: str | Path, name: str) -> Sequence:
    path = Path(folder) / f"{name}.safetensors"
    if not path.exists():
        raise FileNotFoundError(f"{path}: run `radarloc export-inputs --data DATASET --seqs {name} --out {folder}`")
    t = load_file(str(path))
    images = t["images"]
    n = len(images)
    for key, shape in (("position", (n, 3)), ("log_q", (n, 3)), ("timestamps", (n,))):
        if t[key].shape != shape:
            raise ValueError(f"{path}: {key} has shape {t[key].shape}, expected {shape}")
    return Sequence(name, images, t["position"], t["log_q"], t["timestamps"])


def normalization(seqs: list[Sequence]) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis mean and population std of the positions (std floored at
    1e-3), in f64 then cast to f32, as `pose::normalization` computes them."""
    p = np.concatenate([s.position for s in seqs])
    mean = p.mean(0)
    std = np.maximum(np.sqrt(((p - mean) ** 2).mean(0)), 1e-3)
    return mean.astype(np.float32), std.astype(np.float32)


def exp_quaternion(v: np.ndarray) -> np.ndarray:
    """exp of pure quaternions `[..., 3]` → unit quaternions `[..., 4]` (w first)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    safe = np.where(n < 1e-12, 1.0, n)
    k = np.where(n < 1e-12, 0.0, np.sin(n) / safe)
    w = np.where(n < 1e-12, 1.0, np.cos(n))
    return np.concatenate([w, v * k], -1)


def pose_errors(p_hat_m: np.ndarray, logq_hat: np.ndarray, p_m: np.ndarray, logq: np.ndarray):
    """Translation error (m, Euclidean over all three axes) and rotation error
    (degrees, 2·acos|⟨q, q̂⟩|), as `radarloc eval` reports them."""
    t = np.linalg.norm(p_hat_m - p_m, axis=-1)
    dot = np.abs((exp_quaternion(logq_hat) * exp_quaternion(logq)).sum(-1)).clip(max=1.0)
    return t, np.degrees(2.0 * np.arccos(dot))


def error_summary(t: np.ndarray, r: np.ndarray) -> dict:
    """Scans, mean and median of translation (m) and rotation (°) errors,
    as `radarloc eval`'s table rows and `results.json` give them."""
    return {
        "scans": int(len(t)),
        "mean_m": float(t.mean()),
        "median_m": float(np.median(t)),
        "mean_deg": float(r.mean()),
        "median_deg": float(np.median(r)),
    }


def alternate_log_q(log_q: np.ndarray) -> np.ndarray:
    """log of −q for the q of `log_q` (the same rotation from the other
    hemisphere): −v̂·(π − ‖v‖). For a rotation near 180° the two are
    close to ±v̂·π/2 and the dataset's choice between them (q₀ ≥ 0) flips
    with noise."""
    n = np.linalg.norm(log_q, axis=-1, keepdims=True)
    safe = np.where(n < 1e-12, 1.0, n)
    return np.where(n < 1e-12, 0.0, -log_q / safe * (np.pi - n))
