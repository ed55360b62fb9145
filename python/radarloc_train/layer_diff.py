"""Layer by layer, how far the int8 network a blob runs is from the network
that was trained: the QAT forward (`qat.QuantSim` with the run's trained
ranges) against the integer reference's per-layer dump of the same scan.

    radarloc run-reference --model M.rlm --scan DATASET/SEQ/radar/T.png --dump DUMP
    python -m radarloc_train.layer_diff --graph G.json --weights W.safetensors \\
        --ranges W.ranges.json --inputs out/inputs --seq SEQ --dump DUMP

The scan is found in the sequence's exported inputs by the dumped input
image itself (`000_input.bin`), so the two sides cannot be given different
scans. For every int8 layer: the share of int8 codes that differ, the
largest difference (LSB) and the mean signed one; for the float head
outputs the largest absolute difference.

With the blob's rounding simulated (`--rounding tflite`, the default) every
code of every layer is the integer reference's (the test suite checks it on
the shipped model); `--rounding nearest` shows what rounding to nearest
once misses: TFLite's two roundings lift about 1.5 % of codes by one, and
DenseNet's pre-activation BatchNorm on a concatenation (gains up to ×14
in MICRO) stretches such flips, up to 0.9 m and 0.4° per scan on the
shipped model.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load_file

from . import qat
from .data import load_sequence
from .graph import RadarLocNet, load_graph


@dataclass
class LayerDiff:
    index: int
    name: str
    kind: str
    values: int
    # int8 layers: share of codes that differ, max |Δ| and mean Δ in LSB
    # (int8 − QAT); float layers: max |Δ| (None for the LSB figures).
    differ: float | None
    max_lsb: int | None
    mean_lsb: float | None
    max_abs: float | None


def qat_network(
    graph: str, weights: str, ranges: str, rounding: str = "tflite"
) -> tuple[dict, RadarLocNet, qat.QuantSim]:
    """The trained network in eval mode with its trained ranges loaded."""
    desc = load_graph(graph)
    net = RadarLocNet(desc)
    net.load_documented_state(load_file(weights))
    qs = qat.QuantSim(desc, rounding=rounding)
    net.enable_qat(qs)
    qs.load_ranges(desc, json.loads(Path(ranges).read_text()))
    net.eval()
    return desc, net, qs


@torch.no_grad()
def qat_layers(net: RadarLocNet, qs: qat.QuantSim, image: np.ndarray) -> list[tuple[int, torch.Tensor]]:
    """Every op's output (buffer, value `[C, H, W]` or `[C]`) of the QAT
    forward of one u8 image, in op order."""
    seen: list[tuple[int, torch.Tensor]] = []
    activation = qs.activation

    def record(buffer: int, y: torch.Tensor, **kw) -> torch.Tensor:
        out = activation(buffer, y, **kw)
        seen.append((buffer, out.detach().double()[0]))
        return out

    qs.activation = record
    try:
        net(torch.from_numpy(image[None, None]).float().div_(255.0))
    finally:
        qs.activation = activation
    return seen


def group_quant(qs: qat.QuantSim, buffer: int) -> tuple[float, int]:
    g = qs.group[buffer]
    if g in qs.fixed:
        return qs.fixed[g]
    return qat.quant_params(float(qs.lo[g]), float(qs.hi[g]))


def compare(desc: dict, qs: qat.QuantSim, seen: list[tuple[int, torch.Tensor]], dump: Path) -> list[LayerDiff]:
    """Each op's dumped output (`NNN_name.bin`: int8 codes in `C, H, W`
    order, or f32 LE) against its QAT value; ValueError when the dump does
    not hold exactly the graph's ops."""
    files = sorted(dump.glob("[0-9][0-9][0-9]_*.bin"))
    if len(files) != len(desc["ops"]) or len(seen) != len(desc["ops"]):
        raise ValueError(f"{dump}: {len(files)} layer files, the graph has {len(desc['ops'])} ops")
    rows = []
    for op, path, (buffer, y) in zip(desc["ops"], files, seen):
        if not path.name.startswith(f"{op['index']:03}_"):
            raise ValueError(f"{path.name}: expected op {op['index']} ({op['name']})")
        v = y.numpy().reshape(-1)
        if qs.int8[buffer]:
            scale, zp = group_quant(qs, buffer)
            got = np.fromfile(path, dtype=np.int8).astype(np.int64)
            want = np.clip(np.rint(v / scale) + zp, -128, 127).astype(np.int64)
            if got.size != want.size:
                raise ValueError(f"{path.name}: {got.size} values, QAT has {want.size}")
            d = got - want
            rows.append(
                LayerDiff(
                    op["index"],
                    op["name"],
                    op["kind"],
                    d.size,
                    float(np.mean(d != 0)),
                    int(np.abs(d).max()),
                    float(d.mean()),
                    None,
                )
            )
        else:
            got = np.fromfile(path, dtype="<f4").astype(np.float64)
            if got.size != v.size:
                raise ValueError(f"{path.name}: {got.size} values, QAT has {v.size}")
            rows.append(
                LayerDiff(op["index"], op["name"], op["kind"], v.size, None, None, None, float(np.abs(got - v).max()))
            )
    return rows


def find_scan(images: np.ndarray, dump: Path) -> int:
    """The index of the image whose int8 input (u8 − 128) was dumped."""
    files = sorted(dump.glob("000_*.bin"))
    if not files:
        raise ValueError(f"{dump}: no 000_*.bin input layer (run `radarloc run-reference --dump`)")
    code = np.fromfile(files[0], dtype=np.int8)
    flat = images.reshape(len(images), -1)
    if code.size != flat.shape[1]:
        raise ValueError(f"{files[0].name}: {code.size} pixels, the inputs have {flat.shape[1]}")
    hits = np.nonzero((flat.astype(np.int16) - 128 == code).all(1))[0]
    if len(hits) == 0:
        raise ValueError(f"{dump}: its input image is not one of the sequence's")
    return int(hits[0])


def main(argv: list[str] | None = None) -> list[LayerDiff]:
    ap = argparse.ArgumentParser(prog="python -m radarloc_train.layer_diff", description=__doc__.split("\n\n")[0])
    ap.add_argument("--graph", required=True, help="`radarloc inspect --preset P --graph` output")
    ap.add_argument("--weights", required=True, help="the trained weights (safetensors)")
    ap.add_argument("--ranges", required=True, help="their trained ranges (the file `pack --ranges` took)")
    ap.add_argument("--inputs", required=True, help="`radarloc export-inputs` folder")
    ap.add_argument("--seq", required=True, help="the sequence the dumped scan is from")
    ap.add_argument("--dump", required=True, help="`radarloc run-reference --dump` folder")
    ap.add_argument(
        "--rounding", choices=["tflite", "nearest"], default="tflite", help="the simulation's rounding (qat.QuantSim)"
    )
    ap.add_argument("--json", help="also write the rows here")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    try:
        desc, net, qs = qat_network(a.graph, a.weights, a.ranges, a.rounding)
        seq = load_sequence(a.inputs, a.seq)
        k = find_scan(seq.images, Path(a.dump))
        rows = compare(desc, qs, qat_layers(net, qs, seq.images[k]), Path(a.dump))
    except (ValueError, KeyError, FileNotFoundError) as e:
        raise SystemExit(f"layer_diff: {e}") from None
    print(f"scan {seq.timestamps[k]} ({a.seq} #{k}): int8 (integer reference) − QAT forward")
    print("| op | layer | kind | values | codes differing | max |Δ| | mean Δ |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        if r.differ is None:
            print(f"| {r.index} | {r.name} | {r.kind} | {r.values} | float | {r.max_abs:.3g} | |")
        else:
            print(
                f"| {r.index} | {r.name} | {r.kind} | {r.values} | {100 * r.differ:.2f} % | {r.max_lsb} LSB | {r.mean_lsb:+.4f} |"
            )
    if a.json:
        Path(a.json).write_text(json.dumps([r.__dict__ for r in rows], indent=1))
    return rows


if __name__ == "__main__":
    main()
