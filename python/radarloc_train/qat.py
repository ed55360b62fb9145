"""Quantization-aware training: the int8 arithmetic of `radarloc pack`
(DESIGN §4, `radarloc-host/src/tools/ptq.rs`) simulated in the forward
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

Gradients pass straight through the rounding (zero outside the clamp), as
`torch.fake_quantize_*` define them. The trainer writes the tracked ranges
beside every exported weights file (`*.ranges.json`, `QuantSim.ranges`):
`pack --ranges` quantizes with exactly them, so the int8 network is the one
that was trained (the TFLite converter's QAT flow); without it `pack`
calibrates its own ranges on real scans, as for any float model.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

INPUT_QUANT = (1.0 / 255.0, -128)
SIGMOID_QUANT = (1.0 / 256.0, -128)
# Values per group and batch the percentile is taken over (a strided sample).
SAMPLE = 1 << 16


def quant_params(lo: float, hi: float) -> tuple[float, int]:
    """`ptq::quant_params`: asymmetric int8 covering [lo, hi] ∪ {0}."""
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    scale = (hi - lo) / 255.0 if hi > lo else 1.0 / 255.0
    zp = int(max(-128.0, min(127.0, round(-128.0 - lo / scale))))
    return scale, zp


def fake_quant_weight(w: torch.Tensor) -> torch.Tensor:
    """Symmetric per-output-channel int8 (±127), `ptq::quantize_rows`."""
    w = w.float()
    flat = w.reshape(w.shape[0], -1)
    scale = (flat.abs().amax(1).detach() / 127.0).clamp_min(1e-12)
    zp = torch.zeros(w.shape[0], dtype=torch.int32)
    return torch.fake_quantize_per_channel_affine(w, scale, zp, 0, -127, 127)


class QuantSim(nn.Module):
    """Activation ranges per quantization group (buffers: saved with the
    checkpoint) and the fake quantizers the network calls."""

    def __init__(self, desc: dict, percentile: float = 99.9, momentum: float = 0.01, observe_every: int = 4):
        super().__init__()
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

    def activation(self, buffer: int, y: torch.Tensor) -> torch.Tensor:
        """`y` as int8 in `buffer`'s group would hold it (identity for
        float outputs, and before the group has a range)."""
        if not self.int8[buffer]:
            return y
        g = self.group[buffer]
        if self._observing and g not in self.fixed:
            flat = y.detach().float().reshape(-1)
            step = max(1, flat.numel() // SAMPLE)
            self._pending.setdefault(g, []).append(flat[::step])
        if not self.enabled:
            return y
        if g in self.fixed:
            scale, zp = self.fixed[g]
        elif bool(self.seen[g]):
            scale, zp = quant_params(float(self.lo[g]), float(self.hi[g]))
        else:
            return y
        return torch.fake_quantize_per_tensor_affine(y.float(), scale, zp, -128, 127).to(y.dtype)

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
            raise ValueError(f"ranges of {doc.get('preset')} ({doc.get('fingerprint')}), the graph is {desc['name']} ({desc['fingerprint']})")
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
            lo, hi = torch.quantile(v, torch.tensor([self.tail, 1.0 - self.tail]))
            if bool(self.seen[g]):
                self.lo[g] += self.momentum * (lo - self.lo[g])
                self.hi[g] += self.momentum * (hi - self.hi[g])
            else:
                self.lo[g], self.hi[g] = lo, hi
                self.seen[g] = True
        self._pending = {}


def folded_conv(conv: nn.Conv2d, bn: nn.BatchNorm2d | None, broadcast: int) -> tuple[torch.Tensor, torch.Tensor | None]:
    """The weight and bias `pack` quantizes: BatchNorm (running statistics)
    folded in, a `broadcast`-times repeated input summed out."""
    w = conv.weight
    b = conv.bias
    if bn is not None:
        k = bn.weight / torch.sqrt(bn.running_var + bn.eps)
        w = w * k.reshape(-1, 1, 1, 1)
        b0 = b if b is not None else torch.zeros_like(bn.running_mean)
        b = bn.bias + (b0 - bn.running_mean) * k
    if broadcast > 1:
        cout, cin, kh, kw = w.shape
        w = w.reshape(cout, broadcast, cin // broadcast, kh, kw).sum(1)
    return w, b


def conv_forward(m: nn.Module, op: dict, x: torch.Tensor) -> torch.Tensor:
    """A conv op with folded, fake-quantized weights (input not repeated:
    the broadcast is in the weights)."""
    w, b = folded_conv(m.conv, m.bn if op["bn"] else None, op["broadcast"])
    y = F.conv2d(x, fake_quant_weight(w).to(x.dtype), None if b is None else b.to(x.dtype), op["stride"], op["pad"])
    return F.relu(y) if op["relu"] else y


def linear_forward(m: nn.Module, x: torch.Tensor) -> torch.Tensor:
    return F.linear(x, fake_quant_weight(m.linear.weight).to(x.dtype), m.linear.bias.to(x.dtype))
