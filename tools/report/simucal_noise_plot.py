#!/usr/bin/env python3
"""The Allan deviation figure of a NOISE.json (simucal noise --plot).

Run as `PYTHON simucal_noise_plot.py NOISE.json OUT.png`. Reads only
NOISE.json (docs/formats.md): per channel the log-log Allan deviation with
its confidence band, each resolved term as a line of its slope
(quantization -1, white noise -1/2, bias instability 0, random walk +1/2,
ramp +1), the fit (adev_fit: every fitted term), and the fitted values with
their sigmas in the legend (natural units); a term the log does not resolve
is listed with its upper bound.

Exit codes: 0 done, 3 matplotlib or numpy missing, 4 NOISE.json unusable.
"""
import json
import math
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:
    sys.stderr.write(
        "simucal_noise_plot.py: %s for %s: install python3-matplotlib and python3-numpy "
        "(Debian; scripts/setup does it) or point --python / SIMUCAL_PYTHON at a Python that has them\n"
        % (e, sys.executable))
    sys.exit(3)

CHANNELS = ["gx", "gy", "gz", "ax", "ay", "az"]
# The Allan deviation in natural units: deg/h for gyros, micro-g for accelerometers.
ADEV_UNIT = {"rad/s": ("deg/h", 180.0 / math.pi * 3600.0), "m/s^2": ("ug", 1.0 / 9.80665e-6)}
# Each term: its Allan variance per unit coefficient^2, a label, a line style.
TERMS = [
    ("quantization", lambda t: 3.0 / t**2, "quantization Q", (0, (1, 1))),
    ("white", lambda t: 1.0 / t, "white N", (0, (5, 2))),
    ("bias_instability", lambda t: 2.0 * math.log(2.0) / math.pi + 0.0 * t, "bias instability B", (0, (8, 2, 2, 2))),
    ("random_walk", lambda t: t / 3.0, "random walk K", (0, (3, 2, 1, 2))),
    ("ramp", lambda t: t**2 / 2.0, "ramp R", (0, (2, 3))),
]
COLORS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e"]


def fail(message):
    sys.stderr.write("simucal_noise_plot.py: %s\n" % message)
    sys.exit(4)


def fmt(v):
    return "%.4g" % v


def read(path):
    """NOISE.json as a dict; exits 4 naming the file when it is unusable."""
    try:
        with open(path) as f:
            noise = json.load(f)
        noise["channels"]
    except (OSError, ValueError, KeyError) as e:
        fail("cannot read %s: %s" % (path, e))
    return noise


def draw(noise, path, out_png):
    """The figure of NOISE.json (read from path) into out_png (also used by simucal_report.py)."""
    channels = noise["channels"]
    fig, axes = plt.subplots(2, 3, figsize=(16, 10), dpi=100)
    for k, name in enumerate(CHANNELS):
        ax = axes[k // 3][k % 3]
        ch = channels.get(name)
        if ch is None:
            fail("%s: no channel %s" % (path, name))
        unit, per = ADEV_UNIT.get(ch.get("unit"), (ch.get("unit", ""), 1.0))
        tau = np.array(ch["tau_s"], dtype=float)
        adev = np.array(ch["adev"], dtype=float) * per
        low = np.array(ch["adev_low"], dtype=float) * per
        high = np.array(ch["adev_high"], dtype=float) * per
        ax.fill_between(tau, low, high, color="#9ecae1", alpha=0.6, lw=0, label="confidence interval")
        ax.plot(tau, adev, "o", ms=3, color="#08519c", label="Allan deviation")
        dense = np.logspace(math.log10(tau[0]), math.log10(tau[-1]), 200)
        for (key, basis, label, style), color in zip(TERMS, COLORS):
            term = ch["fit"][key]
            natural = term.get("natural", {})
            if term.get("value") is None:
                bound = natural.get("upper_bound")
                text = "%s: not resolved (< %s %s)" % (label, fmt(bound), natural.get("unit", "")) if bound else \
                    "%s: not resolved" % label
                ax.plot([], [], " ", label=text)
                continue
            avar = term["value"] ** 2 * np.array([basis(t) for t in dense])
            ax.plot(dense, np.sqrt(avar) * per, linestyle=style, color=color, lw=1.3,
                    label="%s = %s +- %s %s" % (label, fmt(natural["value"]), fmt(natural["sigma"]),
                                                natural["unit"]))
        if "adev_fit" in ch:  # every fitted term, resolved or not
            ax.plot(tau, np.array(ch["adev_fit"], dtype=float) * per, "-", color="black", lw=1.0, label="fit")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(name)
        ax.set_xlabel("averaging time tau, s")
        ax.set_ylabel("Allan deviation, %s" % unit)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    source = noise.get("source", {})
    conf = noise.get("method", {}).get("confidence")
    fig.suptitle("Allan deviation of %s (%s log, %.6g s)%s" % (
        source.get("path", "?"), source.get("output", "?"),
        source.get("t_last_s", 0.0) - source.get("t_first_s", 0.0),
        ", band %.1f %%" % (100.0 * conf) if conf else ""))
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    try:
        fig.savefig(out_png, format="png", metadata={"Software": None})
    except OSError as e:
        fail("cannot write %s: %s" % (out_png, e))
    plt.close(fig)


def main():
    if len(sys.argv) != 3:
        fail("usage: simucal_noise_plot.py NOISE.json OUT.png")
    draw(read(sys.argv[1]), sys.argv[1], sys.argv[2])


if __name__ == "__main__":
    main()
