#!/usr/bin/python3
"""Opens a Viab kernel file with h5py, as a user would, and checks its documented layout
(docs/kernel-format.md). Usage: check_kernel_h5py.py KERNEL.h5 [MIN_KERNEL_FRACTION]"""
import sys
import zlib

import h5py
import numpy as np


def main(path, min_fraction):
    with h5py.File(path, "r") as f:
        assert f.attrs["format"].decode() == "viab.kernel", f.attrs["format"]
        assert int(f.attrs["format_version"]) == 2
        names = [n.decode() for n in f["axes/names"][()]]
        nodes = [int(n) for n in f["axes/nodes"][()]]
        value = f["value"][()]
        assert value.dtype == np.float32, value.dtype
        assert list(value.shape) == nodes, (value.shape, nodes)
        assert f["value"].attrs["dimensions"].decode() == ",".join(names)
        crc = zlib.crc32(value.astype("<f4").tobytes()) & 0xFFFFFFFF
        assert crc == int(f["value"].attrs["crc32"]), "crc32 mismatch"
        for i, n in enumerate(nodes):
            c = f["axes/coordinates_%d" % i][()]
            assert len(c) == n and abs(c[0] - f["axes/lower"][i]) < 1e-12
        stats = f["stats"]
        iterations = int(stats.attrs["iterations"])
        assert len(stats["residual_history"]) == iterations
        assert len(stats["kernel_history"]) == iterations
        fraction = float(np.mean(value <= 0))
        assert abs(fraction - float(stats.attrs["kernel_fraction"])) < 1e-9
        assert fraction >= min_fraction, fraction
        print("h5py: %s %s %s, kernel fraction %.4f, %d iterations, stop %s" % (
            path, names, value.shape, fraction, iterations,
            stats.attrs["stop_reason"].decode()))


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 0.0)
