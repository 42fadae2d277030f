#!/usr/bin/python3
"""Compares two Viab kernel files node by node: the sign of V (V <= 0: in the kernel) must
agree at every node and max |V_a - V_b| must stay within MAX_DIFF.
Usage: compare_kernels.py A.h5 B.h5 MAX_DIFF"""
import sys

import h5py
import numpy as np


def values(f):
    """V at every node: a composite's (parts/<i>/value, docs/kernel-format.md) one after another."""
    if "parts" in f:
        return np.concatenate([f["parts/%d/value" % i][()].astype(np.float64).ravel()
                               for i in range(int(f["parts"].attrs["count"]))])
    return f["value"][()].astype(np.float64)


def main(a_path, b_path, max_diff):
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        va, vb = values(a), values(b)
        ia, ib = int(a["stats"].attrs["iterations"]), int(b["stats"].attrs["iterations"])
    assert va.shape == vb.shape, (va.shape, vb.shape)
    sign = int(np.count_nonzero((va <= 0) != (vb <= 0)))
    diff = float(np.max(np.abs(va - vb)))
    print("compare: %s vs %s: %d nodes, %d sign disagreements, max |dV| %.3e (limit %.1e), "
          "kernel %.4f vs %.4f, %d vs %d sweeps" % (
              a_path, b_path, va.size, sign, diff, max_diff, np.mean(va <= 0),
              np.mean(vb <= 0), ia, ib))
    return 0 if sign == 0 and diff <= max_diff else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], float(sys.argv[3])))
