"""The RadarLoc network in PyTorch, built from the graph description that
`radarloc inspect --preset P --graph` prints (the Rust side's lowered graph:
the single source of truth; nothing here describes a layer by hand).

Float semantics per op are those of the host f32 reference
(`radarloc-host/src/nn/float_ref.rs`); parameters carry the documented tensor
names (`radarloc-host/src/nn/names.rs`), so `state_dict_for_export` is what
`radarloc pack` takes unchanged.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F

from . import qat

SUPPORTED_VERSION = 1


def load_graph(source: str | os.PathLike) -> dict:
    """A graph description from a JSON file, or from a preset name by running
    the `radarloc` binary (`$RADARLOC`, else `radarloc` on PATH)."""
    path = Path(source)
    if path.suffix == ".json" or path.exists():
        desc = json.loads(path.read_text())
    else:
        exe = os.environ.get("RADARLOC") or shutil.which("radarloc")
        if exe is None:
            raise FileNotFoundError("no graph JSON given and no radarloc binary: set RADARLOC or pass a .json file")
        out = subprocess.run(
            [exe, "inspect", "--preset", str(source), "--graph"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        desc = json.loads(out)
    if desc.get("version") != SUPPORTED_VERSION:
        raise ValueError(f"graph description version {desc.get('version')}, expected {SUPPORTED_VERSION}")
    return desc


class RadarLocNet(nn.Module):
    """The lowered graph as a module: one entry of `layers` per op (an empty
    module for parameter-free ops)."""

    def __init__(self, desc: dict):
        super().__init__()
        self.desc = desc
        self.width = int(desc["input_width"])
        eps = float(desc["bn_eps"])
        self.ops = desc["ops"]
        self.buffers_desc = desc["buffers"]
        layers = []
        self._names: list[tuple[int, str, str]] = []  # (op, attribute, documented module name)
        for op in self.ops:
            m = nn.Module()
            t = op["tensors"]
            w, b, bn = t["weight"], t["bias"], t["batch_norm"]
            if op["kind"] == "conv" and w is not None:
                cout, cin, k, _ = w["shape"]
                m.conv = nn.Conv2d(cin, cout, k, stride=op["stride"], padding=op["pad"], bias=b is not None)
                self._names.append((op["index"], "conv", w["name"][: -len(".weight")]))
            if op["kind"] == "fully_connected" and w is not None:
                cout, cin = w["shape"]
                m.linear = nn.Linear(cin, cout)
                self._names.append((op["index"], "linear", w["name"][: -len(".weight")]))
            if bn is not None:
                m.bn = nn.BatchNorm2d(bn["channels"], eps=eps)
                self._names.append((op["index"], "bn", bn["name"]))
            layers.append(m)
        self.layers = nn.ModuleList(layers)
        self.qsim: qat.QuantSim | None = None
        self.reset_parameters()

    def enable_qat(self, qsim: qat.QuantSim) -> None:
        """Quantization-aware from now on (`qat` module): folded,
        fake-quantized weights, fake-quantized activations, BatchNorm
        statistics frozen."""
        self.qsim = qsim
        self.train(self.training)

    def train(self, mode: bool = True):
        super().train(mode)
        if self.qsim is not None:
            for m in self.modules():
                if isinstance(m, nn.BatchNorm2d):
                    m.eval()
        return self

    def reset_parameters(self) -> None:
        """He-normal (fan-in, ReLU gain) convolutions and linear layers,
        zero biases, identity BatchNorm: what the burn trainer starts from,
        and what a ReLU network without BN in its head needs (PyTorch's
        default uniform init has a sixth of the variance)."""
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.Linear)):
                nn.init.kaiming_normal_(m.weight, mode="fan_in", nonlinearity="relu")
                if m.bias is not None:
                    nn.init.zeros_(m.bias)

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`images` `[N, 1, W, W]` = pixel / 255 → (normalized translation
        `[N, 3]`, log q `[N, 3]`)."""
        n = images.shape[0]
        pieces: list[list[tuple[int, torch.Tensor]]] = [[] for _ in self.buffers_desc]

        def read(v: dict) -> torch.Tensor:
            parts = [(c0, t) for c0, t in pieces[v["buffer"]] if v["c0"] <= c0 < v["c0"] + v["c"]]
            parts.sort(key=lambda p: p[0])
            return parts[0][1] if len(parts) == 1 else torch.cat([t for _, t in parts], 1)

        out = {}
        qs = self.qsim
        if qs is not None:
            qs.begin(self.training)
        for op, m in zip(self.ops, self.layers):
            kind = op["kind"]
            ins = op["inputs"]

            def in_scale(k: int, ins=ins) -> float | None:
                # The scale of input k (a concatenated conv's two inputs
                # share their consumer's group); None before it has a range.
                q = qs.quant(ins[k]["buffer"]) if qs is not None else None
                return q[0] if q is not None else None

            # What the requantization sees (qat.QuantSim.activation): the
            # accumulator's unit or an average pool's window.
            acc_scale, count = None, None
            if kind == "quantize":
                y = images
            elif kind == "conv":
                x = read(ins[0]) if len(ins) == 1 else torch.cat([read(ins[0]), read(ins[1])], 1)
                if qs is not None and qs.enabled and hasattr(m, "conv"):
                    y, acc_scale = qat.conv_forward(m, op, x, in_scale(0))
                    y = qs.activation(op["output"]["buffer"], y, acc_scale=acc_scale)
                    pieces[op["output"]["buffer"]].append((op["output"]["c0"], y))
                    continue
                if op["broadcast"] > 1:
                    x = x.repeat(1, op["broadcast"], 1, 1)
                y = m.conv(x) if hasattr(m, "conv") else x
                if op["bn"]:
                    y = m.bn(y)
                if op["relu"]:
                    y = F.relu(y)
            elif kind == "affine":
                if qs is not None and qs.enabled:
                    y, acc_scale = qat.affine_forward(m.bn, read(ins[0]), in_scale(0))
                else:
                    y = m.bn(read(ins[0]))
                if op["relu"]:
                    y = F.relu(y)
            elif kind == "max_pool":
                y = F.max_pool2d(read(ins[0]), op["k"], op["stride"], op["pad"])
            elif kind == "avg_pool":
                y = F.avg_pool2d(read(ins[0]), op["k"], op["stride"])
                count = op["k"] * op["k"]
            elif kind == "upsample2x":
                _, h, w = self.buffers_desc[op["output"]["buffer"]]["shape"]
                y = read(ins[0]).repeat_interleave(2, 2).repeat_interleave(2, 3)[:, :, :h, :w]
                acc_scale = in_scale(0)
            elif kind == "mean":
                x = read(ins[0])
                g = op["groups"]
                y = x.reshape(n, g, x.shape[1] // g, x.shape[2], x.shape[3]).mean(1)
                acc_scale = None if in_scale(0) is None else in_scale(0) / g
            elif kind == "sigmoid":
                y = torch.sigmoid(read(ins[0]))
            elif kind == "mul":
                y = read(ins[0]) * read(ins[1])
                acc_scale = None if None in (in_scale(0), in_scale(1)) else in_scale(0) * in_scale(1)
            elif kind == "add":
                y = read(ins[0]) + read(ins[1])
                if op["relu"]:
                    y = F.relu(y)
            elif kind == "global_avg_pool":
                x = read(ins[0])
                y = x.mean((2, 3), keepdim=True)
                count = x.shape[2] * x.shape[3]
            elif kind == "fully_connected":
                x = read(ins[0]).flatten(1)
                if qs is not None and qs.enabled:
                    y, acc_scale = qat.linear_forward(m, x, in_scale(0))
                else:
                    y = m.linear(x)
                if op["relu"]:
                    y = F.relu(y)
                if op.get("head_output"):
                    out[op["head_output"]] = y
                y = y.reshape(n, -1, 1, 1)
            else:
                raise ValueError(f"op {op['index']}: unknown kind {kind!r}")
            if qs is not None:
                y = qs.activation(op["output"]["buffer"], y, acc_scale=acc_scale, count=count)
            pieces[op["output"]["buffer"]].append((op["output"]["c0"], y))
        if qs is not None:
            qs.end(self.training)
        return out["p"], out["log_q"]

    def documented_state(self) -> dict[str, torch.Tensor]:
        """Every trained tensor under its documented name (fp32, CPU)."""
        st: dict[str, torch.Tensor] = {}
        for index, attr, name in self._names:
            mod = getattr(self.layers[index], attr)
            if attr == "bn":
                st[f"{name}.weight"] = mod.weight
                st[f"{name}.bias"] = mod.bias
                st[f"{name}.running_mean"] = mod.running_mean
                st[f"{name}.running_var"] = mod.running_var
            else:
                st[f"{name}.weight"] = mod.weight
                if mod.bias is not None:
                    st[f"{name}.bias"] = mod.bias
        return {k: v.detach().float().cpu().contiguous() for k, v in st.items()}

    def load_documented_state(self, st: dict[str, torch.Tensor]) -> None:
        """Loads tensors named as `documented_state` gives them (shapes checked)."""
        own = self.documented_state()
        missing = sorted(set(own) - set(st))
        if missing:
            raise KeyError(f"missing tensors: {missing[:5]}{'…' if len(missing) > 5 else ''}")
        with torch.no_grad():
            for index, attr, name in self._names:
                mod = getattr(self.layers[index], attr)
                fields = ["weight", "bias", "running_mean", "running_var"] if attr == "bn" else ["weight", "bias"]
                for f in fields:
                    key = f"{name}.{f}"
                    if key not in st:
                        continue
                    dst = getattr(mod, f)
                    if dst is None:
                        continue
                    src = st[key]
                    if tuple(src.shape) != tuple(dst.shape):
                        raise ValueError(f"{key}: shape {tuple(src.shape)}, expected {tuple(dst.shape)}")
                    dst.copy_(src.to(dst.dtype))
