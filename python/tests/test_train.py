"""Conformance of the PyTorch training path with the Rust side.

- forward ≡ the host f32 reference (`radarloc forward-float`) within 1e-4
  on exported weights, for every MICRO preset the graph description covers;
- a short training run exports weights that `radarloc pack` takes;
- resuming from a checkpoint continues bit for bit;
- a two-process `torchrun` (gloo) run trains and exports;
- quantization-aware training: BatchNorm folding and the stem's broadcast
  as `pack` does them, every int8 activation on its group's grid, a QAT
  run resumes bit for bit and exports weights `pack` takes, with its
  trained ranges (`pack --ranges`) or calibrated, and `evaluate` on the
  exports reproduces the trainer's validation (QAT forward and float);
- weight averaging: the mean of exported checkpoints, metadata kept,
  mismatched inputs refused.

Needs the `radarloc` binary: `$RADARLOC`, else `target/release/radarloc`.
Run: `python -m unittest discover -s python/tests -v`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load_file

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from radarloc_train import device as devices  # noqa: E402
from radarloc_train import evaluate, layer_diff, qat  # noqa: E402
from radarloc_train.average import average  # noqa: E402
from radarloc_train.data import load_sequence, normalization  # noqa: E402
from radarloc_train.graph import RadarLocNet, load_graph  # noqa: E402
from radarloc_train.train import Batches, TrainConfig, calibrate_ranges, export_weights, run  # noqa: E402

RADARLOC = os.environ.get("RADARLOC", str(ROOT / "target" / "release" / "radarloc"))
SEQS = ["2019-01-10-13-30-44", "2019-01-11-13-46-45"]


def radarloc(*args: str) -> str:
    return subprocess.run([RADARLOC, *args], check=True, capture_output=True, text=True).stdout


class Fixture:
    """Graph JSON and exported fixture inputs, made once."""

    dir: Path | None = None

    @classmethod
    def get(cls) -> Path:
        if cls.dir is None:
            cls.dir = Path(tempfile.mkdtemp(prefix="radarloc-py-"))
            for preset in ("MICRO", "MICRO-UNET", "MICRO-NOATT", "MICRO-RESNET"):
                (cls.dir / f"{preset}.json").write_text(radarloc("inspect", "--preset", preset, "--graph"))
            radarloc(
                "export-inputs",
                "--data",
                str(ROOT / "fixtures" / "sim"),
                "--seqs",
                *SEQS,
                "--out",
                str(cls.dir / "inputs"),
            )
        return cls.dir


def randomize(net: RadarLocNet, seed: int) -> None:
    """Non-trivial BatchNorm statistics and affine parameters, so that an
    eval-mode mistake (or a wrong BN placement) shows."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                n = m.num_features
                m.weight.copy_(0.5 + torch.rand(n, generator=g))
                m.bias.copy_(0.1 * torch.randn(n, generator=g))
                m.running_mean.copy_(0.1 * torch.randn(n, generator=g))
                m.running_var.copy_(0.5 + 1.5 * torch.rand(n, generator=g))


class ForwardConformance(unittest.TestCase):
    def test_forward_equals_the_float_reference(self):
        d = Fixture.get()
        images = load_file(str(d / "inputs" / f"{SEQS[0]}.safetensors"))["images"]
        x = images.float().unsqueeze(1) / 255.0
        for k, preset in enumerate(("MICRO", "MICRO-UNET", "MICRO-NOATT", "MICRO-RESNET")):
            with self.subTest(preset=preset):
                torch.manual_seed(k)
                net = RadarLocNet(load_graph(d / f"{preset}.json"))
                randomize(net, k)
                net.eval()
                w = d / f"{preset}.safetensors"
                export_weights(net, np.zeros(3, np.float32), np.ones(3, np.float32), w, preset)
                out = d / f"{preset}-ref.safetensors"
                radarloc(
                    "forward-float",
                    "--weights",
                    str(w),
                    "--inputs",
                    str(d / "inputs" / f"{SEQS[0]}.safetensors"),
                    "--out",
                    str(out),
                )
                ref = load_file(str(out))
                with torch.no_grad():
                    p, q = net(x)
                dp = (p - ref["p_norm"]).abs().max().item()
                dq = (q - ref["log_q"]).abs().max().item()
                print(f"{preset}: max |Δ| p {dp:.2e}, log q {dq:.2e}")
                self.assertLess(dp, 1e-4)
                self.assertLess(dq, 1e-4)
                # The outputs are not trivially equal (e.g. all zero).
                self.assertGreater(p.abs().max().item(), 1e-3)

    def test_shipped_weights_load_and_match(self):
        d = Fixture.get()
        shipped = ROOT / "fixtures" / "models" / "micro.safetensors"
        net = RadarLocNet(load_graph(d / "MICRO.json")).eval()
        net.load_documented_state(load_file(str(shipped)))
        out = d / "shipped-ref.safetensors"
        inputs = d / "inputs" / f"{SEQS[1]}.safetensors"
        radarloc("forward-float", "--weights", str(shipped), "--inputs", str(inputs), "--out", str(out))
        ref = load_file(str(out))
        x = load_file(str(inputs))["images"].float().unsqueeze(1) / 255.0
        with torch.no_grad():
            p, q = net(x)
        self.assertLess((p - ref["p_norm"]).abs().max().item(), 1e-4)
        self.assertLess((q - ref["log_q"]).abs().max().item(), 1e-4)

    def test_shipped_blob_runs_the_trained_network(self):
        """The shipped blob (packed from fixtures/models/micro.safetensors and
        micro.ranges.json: the ranges QAT trained, or those `pack` calibrated,
        with the weights it quantized) against the QAT forward of those
        weights and ranges, layer by layer (`layer_diff`), on every
        scan of a fixture sequence: with the blob's rounding simulated (`rounding="tflite"`) every
        int8 code of every layer is the integer reference's, and the float
        head outputs agree within 1e-4; rounding to nearest once misses
        codes. A scan of another sequence is refused."""
        d = Fixture.get()
        models = ROOT / "fixtures" / "models"
        args = dict(
            graph=str(d / "MICRO.json"),
            weights=str(models / "micro.safetensors"),
            ranges=str(models / "micro.ranges.json"),
        )
        desc, net, qs = layer_diff.qat_network(**args)
        _, net_nearest, qs_nearest = layer_diff.qat_network(**args, rounding="nearest")
        seq = load_sequence(d / "inputs", SEQS[1])
        with tempfile.TemporaryDirectory() as t:
            self.assertGreaterEqual(len(seq), 3)
            for k in range(len(seq)):
                dump = Path(t) / f"dump-{k}"
                scan = ROOT / "fixtures" / "sim" / SEQS[1] / "radar" / f"{seq.timestamps[k]}.png"
                radarloc(
                    "run-reference", "--model", str(models / "micro.rlm"), "--scan", str(scan), "--dump", str(dump)
                )
                self.assertEqual(layer_diff.find_scan(seq.images, dump), k)
                rows = layer_diff.compare(desc, qs, layer_diff.qat_layers(net, qs, seq.images[k]), dump)
                self.assertEqual(len(rows), len(desc["ops"]))
                codes = [r for r in rows if r.differ is not None]
                self.assertEqual(len(codes), sum(qs.int8[op["output"]["buffer"]] for op in desc["ops"]))
                self.assertEqual([(r.name, r.max_lsb) for r in codes if r.differ > 0], [])
                heads = [r for r in rows if r.differ is None]
                self.assertEqual(len(heads), 2)
                self.assertTrue(all(r.max_abs < 1e-4 for r in heads), heads)
                nearest = layer_diff.compare(
                    desc, qs_nearest, layer_diff.qat_layers(net_nearest, qs_nearest, seq.images[k]), dump
                )
                self.assertGreater(sum(r.differ > 0 for r in nearest if r.differ is not None), 0)
            with self.assertRaises(ValueError):
                layer_diff.find_scan(load_sequence(d / "inputs", SEQS[0]).images, dump)


def small_config(out: Path, epochs: int = 2, **kw) -> TrainConfig:
    d = Fixture.get()
    base = dict(
        graph=str(d / "MICRO.json"),
        inputs=str(d / "inputs"),
        train=SEQS,
        val=SEQS[1],
        out=str(out),
        epochs=epochs,
        steps_per_epoch=3,
        samples_per_batch=2,
        scans_per_sample=2,
        skip=1,
        warmup_steps=2,
        val_every=1,
        bf16=False,
        threads=1,
        geometric=True,
        rel_log_weight_min=0.0,
        # Every test says where it runs; the CUDA ones below say so too.
        device="cpu",
    )
    base.update(kw)
    return TrainConfig(**base)


class Training(unittest.TestCase):
    def test_short_run_exports_packable_weights(self):
        with tempfile.TemporaryDirectory() as t:
            out = Path(t) / "run"
            state = run(small_config(out))
            self.assertEqual(state.epoch, 2)
            self.assertTrue(all(np.isfinite(h["loss"]) for h in state.history))
            self.assertIn("val", state.history[-1])
            blob = Path(t) / "m.rlm"
            radarloc(
                "pack",
                "--weights",
                str(out / "weights.safetensors"),
                "--calibrate",
                str(ROOT / "fixtures" / "sim" / SEQS[0]),
                "--out",
                str(blob),
            )
            self.assertGreater(blob.stat().st_size, 100_000)

    def test_resume_continues_bit_for_bit(self):
        for use_qat in (False, True):
            with self.subTest(qat=use_qat), tempfile.TemporaryDirectory() as t:
                whole, split = Path(t) / "whole", Path(t) / "split"
                kw = dict(qat=True, qat_calibration_batches=2) if use_qat else {}
                run(small_config(whole, epochs=3, **kw))
                run(small_config(split, epochs=3, **kw), max_epochs_this_run=1)
                run(small_config(split, epochs=3, **kw), resume=True)
                a = load_file(str(whole / "weights.safetensors"))
                b = load_file(str(split / "weights.safetensors"))
                self.assertEqual(sorted(a), sorted(b))
                for k in a:
                    self.assertTrue(torch.equal(a[k], b[k]), k)
                # And training moved the weights at all.
                first = load_file(str(whole / "epoch-001.safetensors"))
                self.assertFalse(all(torch.equal(first[k], a[k]) for k in a))
                if use_qat:
                    blob = Path(t) / "m.rlm"
                    radarloc(
                        "pack",
                        "--weights",
                        str(whole / "weights.safetensors"),
                        "--calibrate",
                        str(ROOT / "fixtures" / "sim" / SEQS[0]),
                        "--out",
                        str(blob),
                    )
                    self.assertGreater(blob.stat().st_size, 100_000)
                    # The trained ranges beside every export, resumed alike,
                    # and `pack --ranges` quantizes with them.
                    ranges = whole / "weights.ranges.json"
                    self.assertEqual(ranges.read_text(), (split / "weights.ranges.json").read_text())
                    self.assertTrue((whole / "epoch-001.ranges.json").exists())
                    doc = json.loads(ranges.read_text())
                    self.assertGreater(len(doc["groups"]), 20)
                    self.assertTrue(all(g["lo"] <= 0.0 <= g["hi"] or g["lo"] <= g["hi"] for g in doc["groups"]))
                    trained = Path(t) / "trained.rlm"
                    radarloc(
                        "pack",
                        "--weights",
                        str(whole / "weights.safetensors"),
                        "--ranges",
                        str(ranges),
                        "--out",
                        str(trained),
                    )
                    self.assertEqual(trained.stat().st_size, blob.stat().st_size)
                    self.assertNotEqual(trained.read_bytes(), blob.read_bytes())
                    # The trained network evaluated from its exports (weights
                    # and ranges) is the one the trainer validated.
                    args = [
                        "--graph",
                        str(Fixture.get() / "MICRO.json"),
                        "--weights",
                        str(whole / "weights.safetensors"),
                        "--inputs",
                        str(Fixture.get() / "inputs"),
                        "--seqs",
                        SEQS[1],
                    ]
                    for flag, key in ((["--ranges", str(ranges)], "val"), ([], "val_float")):
                        got = evaluate.main(args + flag)["all"]
                        want = json.loads((whole / "history.json").read_text())[-1][key]
                        for k in ("mean_m", "median_m", "mean_deg", "median_deg"):
                            self.assertAlmostEqual(got[k], want[k], delta=1e-6 * (1 + abs(want[k])), msg=f"{key} {k}")
                    # Ranges started from that file and held (momentum 0)
                    # come out unchanged, while the weights train on.
                    held = Path(t) / "held"
                    run(
                        small_config(
                            held,
                            epochs=1,
                            qat=True,
                            qat_momentum=0.0,
                            init=str(whole / "weights.safetensors"),
                            init_ranges=str(ranges),
                        )
                    )
                    self.assertEqual(json.loads((held / "weights.ranges.json").read_text())["groups"], doc["groups"])
                    w0, w1 = load_file(str(whole / "weights.safetensors")), load_file(str(held / "weights.safetensors"))
                    self.assertFalse(all(torch.equal(w0[k], w1[k]) for k in w0))
                    # A group missing: refused, nothing written.
                    doc["groups"].pop()
                    bad = Path(t) / "bad.ranges.json"
                    bad.write_text(json.dumps(doc))
                    r = subprocess.run(
                        [
                            RADARLOC,
                            "pack",
                            "--weights",
                            str(whole / "weights.safetensors"),
                            "--ranges",
                            str(bad),
                            "--out",
                            str(Path(t) / "bad.rlm"),
                        ],
                        capture_output=True,
                        text=True,
                    )
                    self.assertNotEqual(r.returncode, 0)
                    self.assertIn("no range for quantization group", r.stderr)
                    self.assertFalse((Path(t) / "bad.rlm").exists())
                    with self.assertRaises(ValueError):
                        qat.QuantSim(load_graph(Fixture.get() / "MICRO.json")).load_ranges(
                            load_graph(Fixture.get() / "MICRO.json"), doc
                        )


class QuantizationAware(unittest.TestCase):
    def net_and_images(self) -> tuple[RadarLocNet, torch.Tensor]:
        d = Fixture.get()
        net = RadarLocNet(load_graph(d / "MICRO.json"))
        randomize(net, 7)
        images = load_file(str(d / "inputs" / f"{SEQS[0]}.safetensors"))["images"][:8]
        return net, images.float().unsqueeze(1) / 255.0

    def test_folding_is_conv_then_batch_norm(self):
        net, x = self.net_and_images()
        net.eval()
        checked = 0
        for op, m in zip(net.ops, net.layers):
            if op["kind"] != "conv" or not hasattr(m, "conv"):
                continue
            cin = m.conv.in_channels // op["broadcast"]
            xi = torch.randn(2, cin, 9, 9, generator=torch.Generator().manual_seed(op["index"]))
            with torch.no_grad():
                ref = m.conv(xi.repeat(1, op["broadcast"], 1, 1))
                if op["bn"]:
                    ref = m.bn(ref)
                w, b = qat.folded_conv(m.conv, m.bn if op["bn"] else None, op["broadcast"])
                # Folded in f64, as `pack` folds.
                self.assertEqual(w.dtype, torch.float64)
                got = torch.nn.functional.conv2d(xi.double(), w, b, op["stride"], op["pad"]).float()
            self.assertLess((got - ref).abs().max().item(), 1e-4 * (1 + ref.abs().max().item()), op["name"])
            checked += 1
        self.assertGreater(checked, 20)

    def test_activations_lie_on_their_group_grid(self):
        net, x = self.net_and_images()
        desc = net.desc
        net.enable_qat(qat.QuantSim(desc))
        cfg = small_config(Path("unused"), samples_per_batch=4, scans_per_sample=1)
        train = [load_sequence(cfg.inputs, s) for s in SEQS]
        mean, std = normalization(train)
        calibrate_ranges(net, Batches(train, cfg, mean, std, 0), 2)
        qs = net.qsim
        seen: dict[int, int] = {}
        original = qs.activation

        def check(buffer: int, y: torch.Tensor, **kw) -> torch.Tensor:
            out = original(buffer, y, **kw)
            if qs.int8[buffer]:
                g = qs.group[buffer]
                scale, zp = qs.fixed.get(g) or qat.quant_params(float(qs.lo[g]), float(qs.hi[g]))
                q = out.double() / scale + zp
                self.assertLess((q - q.round()).abs().max().item(), 1e-3, f"buffer {buffer}")
                self.assertGreaterEqual(q.min().item(), -128 - 1e-3)
                self.assertLessEqual(q.max().item(), 127 + 1e-3)
                seen[buffer] = seen.get(buffer, 0) + 1
            return out

        qs.activation = check
        net.eval()
        with torch.no_grad():
            p, _ = net(x)
        self.assertTrue(torch.isfinite(p).all())
        self.assertEqual(len(seen), sum(qs.int8))
        # Quantization changes the output, but not beyond recognition.
        qs.activation = original
        qs.enabled = False
        with torch.no_grad():
            p_float, _ = net(x)
        self.assertGreater((p - p_float).abs().max().item(), 0.0)
        self.assertLess((p - p_float).abs().max().item(), 0.5 * p_float.abs().max().item() + 1e-3)


def tflite_mbqm_scalar(acc: int, m0: int, shift: int) -> int:
    """TFLite's MultiplyByQuantizedMultiplier as its C reads, one int at a
    time (gemmlowp's SaturatingRoundingDoublingHighMul, C's truncating
    division, RoundingDivideByPOT): the oracle of the tensor version."""
    left, right = max(shift, 0), max(-shift, 0)
    a, b = acc * (1 << left), m0
    if a == b == -(1 << 31):
        x = (1 << 31) - 1
    else:
        ab = a * b
        nudge = (1 << 30) if ab >= 0 else 1 - (1 << 30)
        n = ab + nudge
        x = abs(n) // (1 << 31) * (1 if n >= 0 else -1)  # C truncates
    mask = (1 << right) - 1
    remainder, threshold = x & mask, (mask >> 1) + (1 if x < 0 else 0)
    return (x >> right) + (1 if remainder > threshold else 0)


class Requantization(unittest.TestCase):
    def test_multiply_by_quantized_multiplier_is_tflites(self):
        g = torch.Generator().manual_seed(3)
        # Multipliers from 2^-30 to 4 (left shifts too), exact powers of
        # two among them (every rounding a tie somewhere).
        real = torch.exp(torch.empty(1, 24, 1, 1, dtype=torch.float64).uniform_(-21, 1.4, generator=g))
        real[0, :6, 0, 0] = torch.tensor([1.0, 0.5, 2.0**-7, 2.0**-13, 2.0, 0.75], dtype=torch.float64)
        acc = torch.randint(-(1 << 24), 1 << 24, (2, 24, 5, 5), generator=g, dtype=torch.int64)
        acc[0, :, 0, :] = torch.arange(-2, 3)  # ±½-ish values where the ties are
        acc[1, :, 0, :] = torch.tensor([-(1 << 23), -(1 << 12), 1 << 12, (1 << 23) - 1, 0])
        got = qat.multiply_by_quantized_multiplier(acc, real)
        m0, shift = qat.quantize_multiplier(real)
        for n, c, i, j in np.ndindex(*acc.shape):
            want = tflite_mbqm_scalar(int(acc[n, c, i, j]), int(m0[0, c, 0, 0]), int(shift[0, c, 0, 0]))
            self.assertEqual(int(got[n, c, i, j]), want, (n, c, i, j, float(real[0, c, 0, 0])))


class DataParallel(unittest.TestCase):
    def test_two_process_gloo_run(self):
        d = Fixture.get()
        with tempfile.TemporaryDirectory() as t:
            out = Path(t) / "ddp"
            env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT / "python"))
            cmd = [
                sys.executable,
                "-m",
                "torch.distributed.run",
                "--standalone",
                "--nproc-per-node",
                "2",
                "-m",
                "radarloc_train.train",
                "--graph",
                str(d / "MICRO.json"),
                "--inputs",
                str(d / "inputs"),
                "--train",
                *SEQS,
                "--val",
                SEQS[1],
                "--out",
                str(out),
                "--epochs",
                "2",
                "--steps-per-epoch",
                "3",
                "--samples-per-batch",
                "2",
                "--scans-per-sample",
                "2",
                "--skip",
                "1",
                "--warmup-steps",
                "2",
                "--fp32",
                "--threads",
                "1",
                "--device",
                "cpu",
            ]
            r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("2 process(es) on cpu", r.stdout)
            self.assertIn("epoch   2/2", r.stdout)
            w = load_file(str(out / "weights.safetensors"))
            self.assertTrue(all(torch.isfinite(v).all() for v in w.values()))


class Devices(unittest.TestCase):
    def test_resolution(self):
        self.assertEqual(devices.resolve("cpu"), torch.device("cpu"))
        self.assertEqual(devices.resolve("auto").type, "cuda" if torch.cuda.is_available() else "cpu")
        for bad in ("gpu", "cuda:x", "cuda:-1", ""):
            with self.assertRaises(devices.DeviceError, msg=bad):
                devices.resolve(bad)
        if not torch.cuda.is_available():
            with self.assertRaisesRegex(devices.DeviceError, "no CUDA device"):
                devices.resolve("cuda")
        self.assertEqual(devices.backend(torch.device("cpu")), "gloo")
        self.assertEqual(devices.backend(torch.device("cuda", 0)), "nccl")
        cpu = devices.precision(torch.device("cpu"), True)
        self.assertEqual((cpu.dtype, cpu.scaled), (torch.bfloat16, False))
        self.assertFalse(devices.precision(torch.device("cpu"), False).enabled)

    def test_the_command_line_refuses_a_device_it_lacks(self):
        if torch.cuda.is_available():
            self.skipTest("this machine has CUDA: the refusal is for machines without it")
        with tempfile.TemporaryDirectory() as t:
            with self.assertRaisesRegex(SystemExit, "no CUDA device"):
                run(small_config(Path(t) / "run", device="cuda"))

    @unittest.skipUnless(
        torch.cuda.is_available(), "SKIPPED: no CUDA device on this machine, the CUDA run was not tried"
    )
    def test_cuda_run_resumes_on_the_cpu(self):
        with tempfile.TemporaryDirectory() as t:
            out = Path(t) / "run"
            for use_qat in (False, True):
                with self.subTest(qat=use_qat):
                    kw = dict(qat=True, qat_calibration_batches=2) if use_qat else {}
                    state = run(small_config(out, epochs=1, device="cuda", **kw))
                    self.assertTrue(np.isfinite(state.history[-1]["loss"]))
                    # The checkpoint written on the GPU continues on the CPU.
                    state = run(small_config(out, epochs=2, device="cpu", **kw), resume=True)
                    self.assertEqual(state.epoch, 2)
                    w = load_file(str(out / "weights.safetensors"))
                    self.assertTrue(all(torch.isfinite(v).all() for v in w.values()))
                    for f in out.iterdir():
                        f.unlink()


class WeightAveraging(unittest.TestCase):
    def test_mean_of_checkpoints(self):
        from safetensors.numpy import save_file

        with tempfile.TemporaryDirectory() as t:
            a, b, c = (str(Path(t) / f"{n}.safetensors") for n in "abc")
            meta = {"config": "MICRO"}
            save_file({"w": np.array([1.0, 2.0], np.float32), "v": np.array([4.0], np.float32)}, a, metadata=meta)
            save_file({"w": np.array([3.0, 6.0], np.float32), "v": np.array([0.0], np.float32)}, b, metadata=meta)
            tensors, m = average([a, b])
            self.assertEqual(m, meta)
            np.testing.assert_array_equal(tensors["w"], np.array([2.0, 4.0], np.float32))
            np.testing.assert_array_equal(tensors["v"], np.array([2.0], np.float32))
            self.assertEqual(tensors["w"].dtype, np.float32)
            save_file(
                {"w": np.array([1.0, 2.0], np.float32), "v": np.array([4.0], np.float32)},
                c,
                metadata={"config": "MICRO-UNET"},
            )
            with self.assertRaises(ValueError):
                average([a, c])
            save_file({"w": np.array([1.0, 2.0, 3.0], np.float32), "v": np.array([4.0], np.float32)}, c, metadata=meta)
            with self.assertRaises(ValueError):
                average([a, c])


if __name__ == "__main__":
    unittest.main()
