#!/usr/bin/python3
"""Downloads a kernel from viabd, opens it with h5py and plots a 2-D slice with matplotlib.

    PYTHONPATH=build/client/python client/python/examples/plot_slice.py di --x x --y y -o di.png
    ... reduced_demo --x V_K --y gamma_K --at alpha_K=0.1 -o slice.png --keep demo.h5

The kernel file's layout is docs/kernel-format.md: /value (float32, one dimension per axis, C
order), /axes/names, /axes/units and /axes/coordinates_<i>. Axes other than --x and --y sit at
the node nearest their --at value, or nearest their middle (as viabd's GetSlice). The picture
shows V (blue inside the kernel, V <= 0; red outside) and the kernel's boundary V = 0.
"""

import argparse
import os
import sys
import tempfile

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")  # no display: write the PNG only
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import TwoSlopeNorm  # noqa: E402

import viab  # noqa: E402


def axis_value(item):
    name, sep, value = item.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"'{item}': expected AXIS=VALUE")
    return name, float(value)


def read_slice(path, x_axis, y_axis, at):
    """(x coordinates, y coordinates, V[iy][ix], {fixed axis: value}, names, units)."""
    with h5py.File(path, "r") as f:
        names = [s.decode() for s in f["axes/names"][()]]
        units = [s.decode() for s in f["axes/units"][()]]
        lower, upper = f["axes/lower"][()], f["axes/upper"][()]
        coords = [f["axes/coordinates_%d" % i][()] for i in range(len(names))]
        for a in [x_axis, y_axis, *at]:
            if a not in names:
                raise SystemExit(f"plot_slice: kernel has no axis '{a}' (axes: {', '.join(names)})")
        index, fixed = [], {}
        for i, name in enumerate(names):
            if name in (x_axis, y_axis):
                index.append(slice(None))
                continue
            target = at.get(name, 0.5 * (lower[i] + upper[i]))
            k = int(np.argmin(np.abs(coords[i] - target)))
            index.append(k)
            fixed[name] = float(coords[i][k])
        # Only the slice is read from the file, not the whole grid.
        v = f["value"][tuple(index)]
    ix, iy = names.index(x_axis), names.index(y_axis)
    # The remaining dimensions keep the file's axis order: transpose when y comes first.
    v = v.T if ix < iy else v
    return coords[ix], coords[iy], v, fixed, names, units


def plot(path_png, kernel, x, y, v, x_label, y_label, fixed):
    fig, ax = plt.subplots(figsize=(6, 5), dpi=100)
    vmin, vmax = float(np.min(v)), float(np.max(v))
    norm = TwoSlopeNorm(vcenter=0.0, vmin=min(vmin, -1e-9), vmax=max(vmax, 1e-9))
    mesh = ax.pcolormesh(x, y, v, cmap="RdBu_r", norm=norm, shading="nearest")
    if vmin <= 0 <= vmax:
        ax.contour(x, y, v, levels=[0.0], colors="black", linewidths=1.5)
    fig.colorbar(mesh, ax=ax, label="V (<= 0: viable)")
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    title = f"kernel {kernel}"
    if fixed:
        title += " at " + ", ".join(f"{k} = {val:g}" for k, val in fixed.items())
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path_png)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("kernel", help="the kernel's store name")
    p.add_argument("--x", required=True, help="axis along x")
    p.add_argument("--y", required=True, help="axis along y")
    p.add_argument("--at", type=axis_value, action="append", default=[],
                   help="AXIS=VALUE for a fixed axis (default: its middle)")
    p.add_argument("-o", "--output", default="slice.png", help="PNG file to write")
    p.add_argument("--keep", help="keep the downloaded kernel file here (default: a temporary)")
    p.add_argument("--server", default=viab.DEFAULT_TARGET, help="viabd address")
    p.add_argument("--token", help="bearer token (default $VIAB_TOKEN)")
    p.add_argument("--tls", action="store_true", help="use TLS")
    p.add_argument("--tls-ca", help="CA certificate to trust (PEM)")
    p.add_argument("--timeout", type=float, default=viab.DEFAULT_TIMEOUT,
                   help="seconds per call (0: none)")
    args = p.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        h5 = args.keep or os.path.join(tmp, args.kernel + ".h5")
        try:
            with viab.Client(args.server, token=args.token, tls=args.tls, tls_ca=args.tls_ca,
                             timeout=args.timeout) as c:
                size = c.download(args.kernel, h5)
        except viab.ViabError as e:
            print(f"plot_slice: error: {e}", file=sys.stderr)
            return 1
        x, y, v, fixed, names, units = read_slice(h5, args.x, args.y, dict(args.at))

    label = {n: f"{n} [{u}]" if u else n for n, u in zip(names, units)}
    plot(args.output, args.kernel, x, y, v, label[args.x], label[args.y], fixed)
    print(f"downloaded {args.kernel} ({size} bytes); slice {args.x}-{args.y} "
          f"({v.shape[1]} x {v.shape[0]} nodes), {100 * float(np.mean(v <= 0)):.2f} % viable; "
          f"written {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
