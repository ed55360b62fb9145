"""Quantization-aware training: the int8 arithmetic of `radarloc pack`
(ARCHITECTURE.md §4, `radarloc-host/src/tools/ptq.rs`) simulated in the forward
pass, so that the trained float weights are the ones that survive PTQ.

What is simulated, as `pack` will quantize it:

- weights: BatchNorm folded into the convolution it follows (with its
  running statistics, frozen during QAT), the stem's 3-channel broadcast
  summed over input channels, then int8 symmetric per output channel
  (scale max|w|/127, ±127);
- activations: every int8 buffer fake-quantized per quantization *group*
  (the graph description's `group`: concatenated tensors share one scale
  and zero point), asymmetric over a range widened to include 0, the range
  being the group's two-sided percentile (`pack --percentile`, 99.9 by
  default) tracked as an exponential moving average of per-batch
  percentiles over every tensor written into the group in that forward;
- fixed quantizations: the input (1/255, −128) and the sigmoid's output
  (1/256, −128); the head outputs stay float (int32 dequantized).

Rounding (`rounding="tflite"`, the default) is the blob's own, so that
the QAT forward in fp32 is bit-exact with the integer reference (and the
core, and the firmware) on every int8 code: every requantizing op
(convolution, affine, fully connected, upsample, mean, mul) recovers its
int32 accumulator (the bias on its grid, `fake_quant_bias`) and rounds it
as TFLite's `MultiplyByQuantizedMultiplier` does (a Q31 multiplier, then a
rounding shift: two roundings, half away from zero, in int64); the average
pools take the rounded mean of the codes; group scales are f32, as the
blob stores them; BatchNorm is folded in `pack`'s arithmetic (`bn_affine`,
f64 fold). Under bf16 autocast the accumulators are not exact and the
same rounding is applied to the real values. `rounding="nearest"` rounds
to nearest once, as the first QAT cycles trained: about 1.5 % of codes
then land one lower than the blob's, and DenseNet's pre-activation
BatchNorm stretches such flips (`layer_diff`). The ResNet variant's add
keeps round to nearest.

Gradients pass straight through the rounding (zero outside the clamp), as
`torch.fake_quantize_*` define them. The trainer writes the tracked ranges
beside every exported weights file (`*.ranges.json`, `QuantSim.ranges`):
`pack --ranges` quantizes with exactly them, so the int8 network is the one
that was trained (the TFLite converter's QAT flow); without it `pack`
calibrates its own ranges on real scans, as for any float model.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F


def f32(x: float) -> float:
    """`x` rounded to f32 (the blob stores scales as f32)."""
    return float(np.float32(x))


INPUT_QUANT = (f32(1.0 / 255.0), -128)
SIGMOID_QUANT = (1.0 / 256.0, -128)
# Values per group and batch the percentile is taken over (a strided sample).
SAMPLE = 1 << 16


def quant_params(lo: float, hi: float) -> tuple[float, int]:
    """`ptq::quant_params`: asymmetric int8 covering [lo, hi] ∪ {0}, the
    zero point from the f64 scale (half away from zero), the scale then
    stored as f32."""
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    scale = (hi - lo) / 255.0 if hi > lo else 1.0 / 255.0
    z = -128.0 - lo / scale
    # Half away from zero, as `round_half_away` (Rust's `f64::round`).
    zp = math.copysign(math.floor(abs(z) + 0.5), z)
    return f32(scale), int(max(-128.0, min(127.0, zp)))


def fake_quant_weight(w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Symmetric per-output-channel int8 (±127), `ptq::quantize_rows` in
    its f64 arithmetic (scale max|w|/127, half away from zero): the
    fake-quantized weights (float64, straight-through gradient) and their
    per-channel scales."""
    w = w.double()
    flat = w.reshape(w.shape[0], -1)
    scale = (flat.abs().amax(1).detach() / 127.0).clamp_min(1e-12)
    s = scale.reshape(-1, *([1] * (w.dim() - 1)))
    with torch.no_grad():
        wq = round_half_away(w / s).clamp(-127, 127) * s
    return w + (wq - w).detach(), scale


def round_half_away(x: torch.Tensor) -> torch.Tensor:
    """Round half away from zero (C's `round`, Rust's `f64::round`)."""
    return torch.sign(x) * torch.floor(x.abs() + 0.5)


def quantize_multiplier(real: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """TFLite `QuantizeMultiplier` (`reference/tflite.rs`): the Q31
    multiplier M0 and the shift (positive = left), int64 tensors."""
    q, e = torch.frexp(real.double())
    m0 = round_half_away(q * float(1 << 31)).long()
    carry = m0 == (1 << 31)
    m0 = torch.where(carry, m0 // 2, m0)
    e = torch.where(carry, e + 1, e).long()
    small = (real == 0) | (e < -31)
    return torch.where(small, 0, m0), torch.where(small, 0, e)


def multiply_by_quantized_multiplier(acc: torch.Tensor, real: torch.Tensor) -> torch.Tensor:
    """TFLite `MultiplyByQuantizedMultiplier(acc, M0, shift)` on int64
    accumulators, bit for bit: `SaturatingRoundingDoublingHighMul` of
    acc·2^left, then `RoundingDivideByPOT` by the right shift.

    Both in the fewest whole-tensor passes (the QAT forward's hot spot):
    - the high multiply's `(ab + nudge) / 2^31`, truncated, with nudge 2^30
      or 1 − 2^30 by the sign of ab, is ⌊(ab + 2^30) / 2^31⌋ for every ab
      (for ab < 0 truncation is the ceiling, and ⌈n/D⌉ = ⌊(n + D − 1)/D⌋);
      it never saturates, M0 being positive;
    - the divide's `(x >> r) + ((x & mask) > (mask >> 1) + (x < 0))` is
      ⌊(x + h − [x < 0]) / 2^r⌋ with h = 2^(r−1) for r ≥ 1 (half away from
      zero), and x itself for r = 0.
    `tests/test_train.py` checks it against the reference's scalar steps."""
    m0, shift = quantize_multiplier(real)
    left, right = shift.clamp_min(0), (-shift).clamp_min(0)
    if bool((left > 0).any()):
        acc = acc << left
    x = acc * m0
    x += 1 << 30
    x >>= 31
    # −1 (all bits) where x < 0 and r ≥ 1, else 0: x >> 63 is the sign.
    down = x >> 63
    down &= torch.where(right > 0, -1, 0)
    x += down
    x += (torch.ones_like(right) << right) >> 1
    x >>= right
    return x


def tflite_requantize_real(v: torch.Tensor, multiplier: torch.Tensor) -> torch.Tensor:
    """The same rounding on a real `v` (output LSB: the accumulator times
    `multiplier`) when the accumulator is not known exactly (bf16): to
    2^-right LSB first, then by 2^right, both half away from zero."""
    _, e = torch.frexp(multiplier.double())
    step = torch.ldexp(torch.ones_like(v), (-e).clamp_min(0))
    return round_half_away(round_half_away(v * step) / step)


class QuantSim(nn.Module):
    """Activation ranges per quantization group (buffers: saved with the
    checkpoint) and the fake quantizers the network calls."""

    def __init__(
        self,
        desc: dict,
        percentile: float = 99.9,
        momentum: float = 0.01,
        observe_every: int = 4,
        rounding: str = "tflite",
    ):
        super().__init__()
        if rounding not in ("tflite", "nearest"):
            raise ValueError(f"rounding {rounding!r}: tflite or nearest")
        self.rounding = rounding
        bufs = desc["buffers"]
        self.group = [int(b.get("group", i)) for i, b in enumerate(bufs)]
        self.int8 = [b["kind"] == "int8" for b in bufs]
        self.fixed: dict[int, tuple[float, int]] = {}
        for op in desc["ops"]:
            g = self.group[op["output"]["buffer"]]
            if op["kind"] == "quantize":
                self.fixed[g] = INPUT_QUANT
            elif op["kind"] == "sigmoid":
                self.fixed[g] = SIGMOID_QUANT
        self.calibrated = sorted(
            {self.group[op["output"]["buffer"]] for op in desc["ops"]}
            - set(self.fixed)
            - {g for g in range(len(bufs)) if not self.int8[g]}
        )
        self.tail = (1.0 - percentile / 100.0) / 2.0
        self.momentum = momentum
        self.observe_every = observe_every
        self.register_buffer("lo", torch.zeros(len(bufs)))
        self.register_buffer("hi", torch.zeros(len(bufs)))
        self.register_buffer("seen", torch.zeros(len(bufs), dtype=torch.bool))
        self.register_buffer("steps", torch.zeros((), dtype=torch.int64))
        self.enabled = True
        self.always_observe = False
        self._pending: dict[int, list[torch.Tensor]] = {}
        self._observing = False

    def begin(self, training: bool) -> None:
        """Starts a forward pass: observe ranges every `observe_every`-th
        training step (and always before every group has been seen)."""
        first = not bool(self.seen[self.calibrated].all())
        self._observing = self.always_observe or (training and (first or int(self.steps) % self.observe_every == 0))
        self._pending = {}

    def quant(self, buffer: int) -> tuple[float, int] | None:
        """(scale, zero point) of `buffer`'s group, None for a float buffer
        or before the group has a range."""
        if not self.int8[buffer]:
            return None
        g = self.group[buffer]
        if g in self.fixed:
            return self.fixed[g]
        if bool(self.seen[g]):
            return quant_params(float(self.lo[g]), float(self.hi[g]))
        return None

    def activation(
        self, buffer: int, y: torch.Tensor, acc_scale: torch.Tensor | float | None = None, count: int | None = None
    ) -> torch.Tensor:
        """`y` as int8 in `buffer`'s group would hold it (identity for
        float outputs, and before the group has a range). With TFLite
        rounding, `acc_scale` (broadcastable to `y`) is the real value of
        one accumulator unit of a requantizing op (s_in·s_w[c], s_in,
        s_a·s_b, …) and `count` the window of an average pool."""
        if not self.int8[buffer]:
            return y
        g = self.group[buffer]
        if self._observing and g not in self.fixed:
            flat = y.detach().float().reshape(-1)
            step = max(1, flat.numel() // SAMPLE)
            self._pending.setdefault(g, []).append(flat[::step])
        q = self.quant(buffer) if self.enabled else None
        if q is None:
            return y
        scale, zp = q
        if self.rounding == "nearest":
            return torch.fake_quantize_per_tensor_affine(y.float(), scale, zp, -128, 127).to(y.dtype)
        with torch.no_grad():
            v = y.detach().double()
            if count is not None:
                # TFLite's average pool: the rounded mean of the codes.
                total = torch.round((v / scale + zp) * count)
                code = round_half_away(total / count)
            elif acc_scale is not None:
                a = torch.as_tensor(acc_scale, dtype=torch.float64)
                m = a / scale
                if y.dtype in (torch.float32, torch.float64):
                    # The int32 accumulator (bias included), exact in fp32.
                    code = multiply_by_quantized_multiplier(torch.round(v / a).long(), m).double() + zp
                else:
                    # bf16: the real value is all there is.
                    code = tflite_requantize_real(v / scale, m) + zp
            else:
                code = round_half_away(v / scale) + zp
            inside = (code >= -128) & (code <= 127)
            out = ((code.clamp(-128, 127) - zp) * scale).to(y.dtype)
        # Straight through inside the int8 range, zero gradient outside.
        return torch.where(inside, y + (out - y).detach(), out)

    def ranges(self, desc: dict) -> dict:
        """The tracked range of every calibrated group, as `pack --ranges`
        reads it (`radarloc-host/src/tools/trained_ranges.rs`)."""
        return {
            "format": "radarloc-trained-ranges",
            "version": 1,
            "preset": desc["name"],
            "fingerprint": desc["fingerprint"],
            "percentile": 100.0 - 200.0 * self.tail,
            "groups": [
                {"group": g, "lo": float(self.lo[g]), "hi": float(self.hi[g])}
                for g in self.calibrated
                if bool(self.seen[g])
            ],
        }

    @torch.no_grad()
    def load_ranges(self, desc: dict, doc: dict) -> None:
        """Sets every calibrated group's range from a trained-ranges
        document (`ranges`' output); ValueError if it is not for this graph
        or does not cover exactly its calibrated groups."""
        if doc.get("format") != "radarloc-trained-ranges" or doc.get("version") != 1:
            raise ValueError("not a trained-ranges file (format/version)")
        if doc.get("preset") != desc["name"] or doc.get("fingerprint") != desc["fingerprint"]:
            raise ValueError(
                f"ranges of {doc.get('preset')} ({doc.get('fingerprint')}), the graph is {desc['name']} ({desc['fingerprint']})"
            )
        given = {int(g["group"]): (float(g["lo"]), float(g["hi"])) for g in doc["groups"]}
        if sorted(given) != self.calibrated or len(given) != len(doc["groups"]):
            missing = sorted(set(self.calibrated) - set(given))
            extra = sorted(set(given) - set(self.calibrated))
            raise ValueError(f"groups missing {missing}, not calibrated {extra} (or listed twice)")
        for g, (lo, hi) in given.items():
            self.lo[g], self.hi[g] = lo, hi
            self.seen[g] = True

    @torch.no_grad()
    def end(self, training: bool) -> None:
        """Ends a forward pass: folds this pass's percentiles into the ranges."""
        if training:
            self.steps += 1
        for g, parts in self._pending.items():
            v = torch.cat(parts)
            lo, hi = torch.quantile(v, torch.tensor([self.tail, 1.0 - self.tail], device=v.device))
            if bool(self.seen[g]):
                self.lo[g] += self.momentum * (lo - self.lo[g])
                self.hi[g] += self.momentum * (hi - self.hi[g])
            else:
                self.lo[g], self.hi[g] = lo, hi
                self.seen[g] = True
        self._pending = {}


def bn_affine(bn: nn.BatchNorm2d) -> tuple[torch.Tensor, torch.Tensor]:
    """BatchNorm (running statistics) as the per-channel a = γ/√(var+ε),
    t = β − μ·a of `FloatModel::bn_affine`, f32 and correctly rounded at
    every step as Rust computes them (each step in f64, then rounded to
    f32: exact for +, ×, ÷, √; torch's vectorized f32 √/÷ can be one ulp
    off, which moves a multiplier)."""
    var = (bn.running_var.double() + float(np.float32(bn.eps))).float()
    std = torch.sqrt(var.double()).float()
    a = (bn.weight.double() / std.double()).float()
    t = (bn.bias.double() - (bn.running_mean.double() * a.double()).float().double()).float()
    return a, t


def folded_conv(conv: nn.Conv2d, bn: nn.BatchNorm2d | None, broadcast: int) -> tuple[torch.Tensor, torch.Tensor | None]:
    """The weight and bias `pack` quantizes, in its arithmetic: BatchNorm
    (running statistics) as a = γ/√(var+ε) and t = β − μ·a in f32, folded
    in f64 (w·a, b·a + t), a `broadcast`-times repeated input summed out."""
    w = conv.weight.double()
    b = None if conv.bias is None else conv.bias.double()
    if bn is not None:
        a, t = bn_affine(bn)
        w = w * a.double().reshape(-1, 1, 1, 1)
        b = (b * a.double() if b is not None else 0.0) + t.double()
    if broadcast > 1:
        cout, cin, kh, kw = w.shape
        w = w.reshape(cout, broadcast, cin // broadcast, kh, kw).sum(1)
    return w, b


def fake_quant_bias(b: torch.Tensor, acc_scale: torch.Tensor) -> torch.Tensor:
    """The int32 bias on its accumulator grid (`ptq::finish_channels`:
    b/(s_in·s_w[c]) rounded half away from zero), straight through; so the
    accumulator the fp32 output carries is an integer."""
    b = b.double()
    with torch.no_grad():
        bq = round_half_away(b / acc_scale) * acc_scale
    return b + (bq - b).detach()


def conv_forward(
    m: nn.Module, op: dict, x: torch.Tensor, s_in: float | None
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """A conv op with folded, fake-quantized weights and (the input's scale
    `s_in` known) bias (input not repeated: the broadcast is in the
    weights), and its accumulator's unit s_in·s_w `[1, C, 1, 1]`."""
    w, b = folded_conv(m.conv, m.bn if op["bn"] else None, op["broadcast"])
    wq, scale = fake_quant_weight(w)
    acc = None if s_in is None else s_in * scale
    if b is not None and acc is not None:
        b = fake_quant_bias(b, acc)
    y = F.conv2d(x, wq.to(x.dtype), None if b is None else b.to(x.dtype), op["stride"], op["pad"])
    return (F.relu(y) if op["relu"] else y), None if acc is None else acc.reshape(1, -1, 1, 1)


def linear_forward(m: nn.Module, x: torch.Tensor, s_in: float | None) -> tuple[torch.Tensor, torch.Tensor | None]:
    """A fully connected op with fake-quantized weights and bias, and its
    accumulator's unit `[1, C, 1, 1]`."""
    wq, scale = fake_quant_weight(m.linear.weight)
    acc = None if s_in is None else s_in * scale
    b = m.linear.bias if acc is None else fake_quant_bias(m.linear.bias, acc)
    y = F.linear(x, wq.to(x.dtype), b.to(x.dtype))
    return y, None if acc is None else acc.reshape(1, -1, 1, 1)


def affine_forward(bn: nn.BatchNorm2d, x: torch.Tensor, s_in: float | None) -> tuple[torch.Tensor, torch.Tensor | None]:
    """`ptq`'s affine (pre-activation BatchNorm): a = γ/√(var+ε) and
    t = β − μ·a in f32, the gain as ±127 times |a|/127 (exact) and t on
    the accumulator grid s_in·|a|/127; and that unit `[1, C, 1, 1]`."""
    a, t = bn_affine(bn)
    t = t.double()
    if s_in is None:
        return x * a.reshape(1, -1, 1, 1).to(x.dtype) + t.reshape(1, -1, 1, 1).to(x.dtype), None
    acc = s_in * (a.double().abs().detach() / 127.0).clamp_min(1e-12)
    t = fake_quant_bias(t, acc)
    return x * a.reshape(1, -1, 1, 1).to(x.dtype) + t.reshape(1, -1, 1, 1).to(x.dtype), acc.reshape(1, -1, 1, 1)
