"""Weight averaging of exported checkpoints (SWA, Izmailov et al. 2018).

The mean of several epochs' exported weights from the end of one cosine
cycle: ``python -m radarloc_train.average OUT.safetensors A.safetensors
B.safetensors ...``. Every tensor is averaged in float64 and written back in
its dtype; the ``config`` metadata (which ``radarloc pack`` reads) must be
the same in every input and is kept. BatchNorm statistics are averaged too:
exact for quantization-aware checkpoints, whose statistics are frozen (the
same in every epoch), an approximation otherwise.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from safetensors import safe_open
from safetensors.numpy import save_file


def average(paths: list[str]) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The element-wise mean of the tensors in ``paths`` and their metadata."""
    if not paths:
        raise ValueError("no checkpoints to average")
    sums: dict[str, np.ndarray] = {}
    dtypes: dict[str, np.dtype] = {}
    metadata: dict[str, str] | None = None
    for path in paths:
        with safe_open(path, framework="np") as f:
            meta = f.metadata() or {}
            if metadata is None:
                metadata = meta
            elif meta != metadata:
                raise ValueError(f"{path}: metadata differs from {paths[0]}'s")
            keys = set(f.keys())
            if sums and keys != set(sums):
                raise ValueError(f"{path}: tensor names differ from {paths[0]}'s")
            for k in keys:
                t = f.get_tensor(k)
                dtypes.setdefault(k, t.dtype)
                if k in sums:
                    if sums[k].shape != t.shape:
                        raise ValueError(f"{path}: {k} has shape {t.shape}, not {sums[k].shape}")
                    sums[k] += t.astype(np.float64)
                else:
                    sums[k] = t.astype(np.float64)
    n = float(len(paths))
    return {k: (v / n).astype(dtypes[k]) for k, v in sums.items()}, metadata or {}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="the averaged .safetensors")
    p.add_argument("inputs", nargs="+", help="exported .safetensors of one run")
    a = p.parse_args(argv)
    tensors, metadata = average(a.inputs)
    save_file(tensors, a.out, metadata=metadata)
    print(f"{a.out}: mean of {len(a.inputs)} checkpoints, {len(tensors)} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
