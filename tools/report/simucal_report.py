#!/usr/bin/env python3
"""Figures and report.html of a simucal report folder.

Run by `simucal report` as `PYTHON simucal_report.py REPORT_DIR`. Reads only
what the C++ tool wrote into REPORT_DIR:

  REPORT.json       the calibration (contract.md) with its extensions:
                    per run sample_rate_hz, fit noise, correlation,
                    residuals (whitened), closed_form (composed iterations)
  units.csv         the natural unit of each of the 21 parameters
  convergence.csv   (closed-form - joint) / joint sigma per iteration
  study.csv         optional, `simucal study --csv`
  consistency.csv   optional, `simucal consistency --csv`
  noise.json        optional, the NOISE.json of campaign.yaml imu.noise_json
                    (its Allan deviation figure, by simucal_noise_plot.py)
  thermal_curve.csv optional (report --thermal_degree): the fitted
                    polynomials and their 1-sigma on a grid of temperatures
                    (the table of export --format thermal_table)
  thermal_truth.csv optional: the same of truth.json's true polynomials

Writes REPORT_DIR/figures/*.png and REPORT_DIR/report.html, one file with
the figures embedded (base64) and no external links. Every number in the
tables comes from REPORT.json, converted by units.csv.

Exit codes: 0 done, 3 matplotlib or numpy missing, 4 a file is unusable.
"""
import base64
import csv
import html
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np
except ImportError as e:  # the one message a user needs
    sys.stderr.write(
        "simucal_report.py: %s for %s: install python3-matplotlib and python3-numpy "
        "(Debian; scripts/setup does it) or point --python / SIMUCAL_PYTHON at a Python that has them\n"
        % (e, sys.executable))
    sys.exit(3)

GROUPS = [
    ("acc", "bias", "accelerometer biases"),
    ("acc", "scale", "accelerometer scale factors"),
    ("acc", "misalign", "accelerometer axis angles"),
    ("gyro", "bias", "gyro biases"),
    ("gyro", "scale", "gyro scale factors"),
    ("gyro", "misalign", "gyro axis angles"),
]
TYPE_TITLES = {
    "static accelerometers": "static means, accelerometers",
    "static gyros": "static means, gyros",
    "turn": "turns (links between two statics)",
}
DPI = 110


def fail(message):
    sys.stderr.write("simucal_report.py: %s\n" % message)
    sys.exit(4)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class Units:
    def __init__(self, path):
        self.rows = read_csv(path)
        self.names = [r["parameter"] for r in self.rows]
        self.by_name = {r["parameter"]: r for r in self.rows}

    def unit(self, name):
        return self.by_name[name]["unit"]

    def per_si(self, name):
        return float(self.by_name[name]["per_si"])

    def group(self, sensor, field):
        return [r["parameter"] for r in self.rows if r["sensor"] == sensor and r["field"] == field]


def fmt(v, decimals=4):
    """A table number: fixed decimals, as simucal's text tables print them."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return "%.*f" % (decimals, v)


def p_text(p):
    """A p-value for people: tiny ones as a bound, not as 0 or 1e-228."""
    return "p < 1e-6" if p < 1e-6 else "p = %.1g" % p


def log_axis_plain(ax):
    """Log y axis with plain tick labels (0.5, 1, 2) instead of 2.5x10^0."""
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: "%g" % v))
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def save(fig, folder, name):
    path = os.path.join(folder, "figures", name)
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return path


# ---------------------------------------------------------------- figures


def figure_residuals(report, folder):
    """Whitened residual of every static and turn, per run and type."""
    runs = [r for r in report["runs"] if r.get("residuals")]
    if not runs:
        return None
    types = [t for t in TYPE_TITLES if any(m["type"] == t for r in runs for m in r["residuals"])]
    fig, axes = plt.subplots(len(runs), len(types), figsize=(5.2 * len(types), 2.9 * len(runs) + 1.6),
                             squeeze=False, sharey=True)
    colors = ["tab:blue", "tab:orange", "tab:green"]
    lim = 4.0
    for i, run in enumerate(runs):
        for j, t in enumerate(types):
            ax = axes[i][j]
            ms = [m for m in run["residuals"] if m["type"] == t]
            x = np.arange(len(ms))
            w = np.array([m["whitened"] for m in ms]).reshape(-1, 3)
            lim = max(lim, float(np.nanmax(np.abs(w))) * 1.1 if w.size else lim)
            ax.axhspan(-1, 1, color="0.85", zorder=0, label="1 sigma of its noise")
            ax.axhline(3, color="tab:red", lw=0.8, ls="--")
            ax.axhline(-3, color="tab:red", lw=0.8, ls="--", label="3 sigma")
            for k, label in enumerate(("x (statics), N (turns)", "y (statics), U (turns)",
                                       "z (statics), E (turns)")):
                ax.plot(x + (k - 1) * 0.18, w[:, k], "o", ms=3.5, color=colors[k], label=label)
            ax.set_xticks(x)
            ax.set_xticklabels([m["id"] for m in ms], rotation=90, fontsize=6.5)
            ax.grid(axis="y", alpha=0.3)
            if i == 0:
                ax.set_title(TYPE_TITLES[t], fontsize=10)
            if j == 0:
                ax.set_ylabel("%s\nresidual / noise sigma" % run["name"])
    for row in axes:
        for ax in row:
            ax.set_ylim(-lim, lim)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=9,
               title="components: statics in instrument axes x, y, z; turns in geographic axes N, U, E")
    fig.suptitle("Residuals of the joint fit, each static mean and turn over its white-noise sigma "
                 "(about 68 % inside the grey band when the noise model holds)", fontsize=11)
    fig.tight_layout(rect=(0, 0.85 / (2.9 * len(runs) + 1.6), 1, 1))
    return save(fig, folder, "residuals.png")


def figure_run_to_run(report, units, folder):
    """Every parameter of every run with its 1-sigma error bar."""
    runs = report["runs"]
    fig, axes = plt.subplots(7, 3, figsize=(13, 17))
    names = units.names
    stats = report.get("run_to_run", {})
    for ax, name in zip(axes.flat, names):
        u = units.per_si(name)
        vals = [r["parameters"][name]["value"] * u for r in runs]
        sig = [r["parameters"][name].get("sigma") for r in runs]
        err = [s * u if isinstance(s, (int, float)) else 0.0 for s in sig]
        x = np.arange(len(runs))
        ax.errorbar(x, vals, yerr=err, fmt="o", capsize=4, color="tab:blue", label="run, +- 1 sigma")
        st = stats.get(name)
        if st and "weighted_mean" in st:
            ax.axhline(st["weighted_mean"] * u, color="tab:green", lw=1, ls="--", label="weighted mean")
        title = "%s [%s]" % (name, units.unit(name))
        if st and st.get("differs_beyond_error_bars"):
            title += "  runs differ (%s)" % p_text(st["p_value"])
        ax.set_title(title, fontsize=9, color="tab:red" if st and st.get("differs_beyond_error_bars") else "black")
        ax.set_xticks(x)
        ax.set_xticklabels([r["name"] for r in runs], fontsize=8)
        ax.set_xlim(-0.5, len(runs) - 0.5)
        ax.tick_params(axis="y", labelsize=8)
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle("Run to run: the 21 parameters of every run with 1-sigma error bars (natural units)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    return save(fig, folder, "run_to_run.png")


def figure_convergence(folder, units):
    """|closed-form - joint| / joint sigma after each iteration, RMS over runs."""
    path = os.path.join(folder, "convergence.csv")
    rows = read_csv(path) if os.path.exists(path) else []
    if not rows:
        return None
    methods = sorted({r["method"] for r in rows}, key=lambda m: ["sequential", "scalar"].index(m)
                     if m in ("sequential", "scalar") else 9)
    iters = sorted({int(r["iteration"]) for r in rows})
    acc = {}
    for r in rows:
        acc.setdefault((r["method"], r["parameter"], int(r["iteration"])), []).append(float(r["distance_sigma"]))
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    styles = {"sequential": "-", "scalar": "--"}
    markers = {"sequential": "o", "scalar": "s"}
    for ax, (sensor, field, title) in zip(axes.flat, GROUPS):
        names = units.group(sensor, field)
        cmap = plt.get_cmap("tab10")
        for n_i, name in enumerate(names):
            for m in methods:
                ys = []
                for k in iters:
                    d = acc.get((m, name, k), [])
                    ys.append(math.sqrt(sum(v * v for v in d) / len(d)) if d else float("nan"))
                ax.plot(iters, ys, styles.get(m, ":"), marker=markers.get(m, "x"), color=cmap(n_i),
                        label="%s, %s" % (name.split("_", 2)[-1], m))
        ax.axhline(1.0, color="0.4", lw=0.8, ls=":")
        ax.text(iters[0], 1.0, " 1 joint sigma", va="bottom", fontsize=7, color="0.3")
        log_axis_plain(ax)
        ax.set_xticks(iters)
        ax.set_xlabel("closed-form iteration")
        ax.set_ylabel("|closed-form - joint| / joint sigma")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle("Convergence of the closed-form iterations toward the joint solution "
                 "(solid: sequential, dashed: scalar; RMS over the runs)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return save(fig, folder, "convergence.png")


def figure_correlation(run, folder):
    corr = run.get("correlation")
    if not corr:
        return None
    names = corr["parameters"]
    m = np.array([[np.nan if v is None else v for v in row] for row in corr["matrix"]], dtype=float)
    fig, ax = plt.subplots(figsize=(9.5, 8.2))
    im = ax.imshow(m, cmap="RdBu_r", vmin=-1, vmax=1)
    n = len(names)
    ax.set_xticks(range(n))
    ax.set_yticks(range(n))
    ax.set_xticklabels(names, rotation=90, fontsize=7.5)
    ax.set_yticklabels(names, fontsize=7.5)
    for i in range(n):
        for k in range(n):
            if i != k and np.isfinite(m[i, k]) and abs(m[i, k]) >= 0.3:
                ax.text(k, i, "%.1f" % m[i, k], ha="center", va="center", fontsize=5.5,
                        color="white" if abs(m[i, k]) > 0.7 else "black")
    for b in (2.5, 5.5, 8.5, 11.5, 14.5):
        ax.axhline(b, color="0.3", lw=0.6)
        ax.axvline(b, color="0.3", lw=0.6)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="correlation coefficient")
    ax.set_title("Correlation of the 21 parameters, run %s (joint covariance; |r| >= 0.3 written)" % run["name"],
                 fontsize=10)
    fig.tight_layout()
    return save(fig, folder, "correlation_%s.png" % run["name"])


def figure_study(folder, units):
    path = os.path.join(folder, "study.csv")
    if not os.path.exists(path):
        return None
    rows = read_csv(path)
    if not rows:
        fail("study.csv holds no rows")
    fig, axes = plt.subplots(2, 3, figsize=(14, 9.5))
    methods = []
    for r in rows:
        if r["method"] not in methods:
            methods.append(r["method"])
    cmap = plt.get_cmap("tab10")
    for ax, (sensor, field, title) in zip(axes.flat, GROUPS):
        names = set(units.group(sensor, field))
        for mi, m in enumerate(methods):
            for it, style in (("1", "--"), ("2", "-")):
                pts = {}
                pred = {}
                relations = set()
                for r in rows:
                    if r["method"] == m and r["iteration"] == it and r["parameter"] in names:
                        x = float(r["roughness_deg"])
                        pts.setdefault(x, []).append(float(r["simulated"]))
                        if r["predicted"]:
                            pred.setdefault(x, []).append(float(r["predicted"]))
                            relations.add(r["relation"])
                xs = sorted(pts)
                ys = [max(pts[x]) * 100.0 for x in xs]
                ax.plot(xs, ys, style, marker="o", ms=4, color=cmap(mi), label="%s, iteration %s" % (m, it))
                if pred:
                    px = sorted(pred)
                    ax.plot(px, [max(pred[x]) * 100.0 for x in px], ":", marker="x", ms=8, color=cmap(mi), lw=1,
                            label="%s, iteration %s, analytic %s" % (
                                m, it, "bound" if relations == {"bound"} else "prediction"))
        log_axis_plain(ax)
        ax.set_xlabel("table roughness, deg (1 sigma per axis)")
        ax.set_ylabel("relative error, % (worst axis of the group)")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, which="both")
    handles, labels = {}, {}
    for ax in axes.flat:  # one legend for all panels, every line once
        for h, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, h)
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("Closed-form methods by simulation: relative error against table roughness (simucal study; "
                 "dashed: iteration 1, solid: iteration 2, x: analytic prediction)", fontsize=11)
    fig.tight_layout(rect=(0, 0.1, 1, 0.96))
    return save(fig, folder, "study_roughness.png")


def figure_normalized_errors(folder, units):
    path = os.path.join(folder, "consistency.csv")
    if not os.path.exists(path):
        return None
    values = {}
    for r in read_csv(path):
        if r["section"] == "normalized_error":
            values.setdefault(r["parameter"], []).append(float(r["value"]))
    if not values:
        fail("consistency.csv has no normalized_error rows: write it with this simucal's `consistency --csv`")
    fig, axes = plt.subplots(7, 3, figsize=(12, 17))
    grid = np.linspace(-4.5, 4.5, 200)
    normal = np.exp(-0.5 * grid * grid) / math.sqrt(2.0 * math.pi)
    for ax, name in zip(axes.flat, units.names):
        v = np.array(values.get(name, []))
        if v.size:
            ax.hist(v, bins=np.linspace(-4.5, 4.5, 31), density=True, color="tab:blue", alpha=0.6,
                    label="%d campaigns" % v.size)
            ax.plot(grid, normal, color="tab:red", lw=1.2, label="N(0, 1)")
            ax.set_title("%s: mean %.2f, std %.2f" % (name, v.mean(), v.std(ddof=1) if v.size > 1 else 0.0),
                         fontsize=9)
        ax.set_xlim(-4.5, 4.5)
        ax.set_xlabel("(joint - truth) / joint sigma", fontsize=8)
        ax.tick_params(labelsize=7)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle("Normalised errors of the joint estimator over simulated campaigns (simucal consistency): "
                 "honest sigmas give N(0, 1)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    return save(fig, folder, "normalized_errors.png")


def read_thermal_table(path):
    """The table of ThermalCompensationCsv: {"temperature_c": array, name: array, name_sigma: array (nan: none)}."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    if not rows:
        fail("%s holds no rows" % path)
    return {k: np.array([float(r[k]) if r[k] not in ("", None) else np.nan for r in rows]) for k in rows[0]}


def figures_thermal(report, units, folder):
    """Per group, each parameter against temperature: the fitted polynomial with its 1-sigma band, each run's own
    estimate with its error bar at its temperature, and the truth's polynomial of a simulated unit."""
    thermal = report.get("thermal")
    curve = read_thermal_table(os.path.join(folder, "thermal_curve.csv"))
    if not thermal or curve is None:
        return []
    truth = read_thermal_table(os.path.join(folder, "thermal_truth.csv"))
    temps = thermal.get("runs", {})
    runs = [r for r in report["runs"] if r["name"] in temps]
    t = curve["temperature_c"]
    out = []
    for sensor, field, title in GROUPS:
        names = units.group(sensor, field)
        cols = 3
        rows = (len(names) + cols - 1) // cols
        # Per parameter two panels: the polynomial itself, and everything less the fitted polynomial, where the
        # band and the error bars (small beside the thermal swing) can be read.
        fig, axes = plt.subplots(2 * rows, cols, figsize=(15, 6.4 * rows), squeeze=False,
                                 gridspec_kw={"height_ratios": [3, 2] * rows})
        for n_i, name in enumerate(names):
            top = axes[2 * (n_i // cols)][n_i % cols]
            low = axes[2 * (n_i // cols) + 1][n_i % cols]
            low.sharex(top)
            u = units.per_si(name)
            v = curve[name] * u
            s = curve[name + "_sigma"] * u
            key = "temperature_gyro_c" if sensor == "gyro" else "temperature_acc_c"
            x = np.array([temps[r["name"]][key] for r in runs])
            y = np.array([r["parameters"][name]["value"] * u for r in runs])
            e = np.array([r["parameters"][name]["sigma"] * u
                          if isinstance(r["parameters"][name].get("sigma"), (int, float)) else 0.0 for r in runs])
            at_runs = np.interp(x, t, v)  # the fitted polynomial at the runs' temperatures (points of the grid)
            top.plot(t, v, color="tab:blue", lw=1.5, label="fitted polynomial")
            low.fill_between(t, -s, s, color="tab:blue", alpha=0.25, lw=0, label="fit +- 1 sigma")
            low.axhline(0.0, color="tab:blue", lw=1.0)
            if truth is not None and name in truth:
                top.plot(t, truth[name] * u, "--", color="tab:green", lw=1.3, label="truth")
                low.plot(t, truth[name] * u - v, "--", color="tab:green", lw=1.3, label="truth")
            for ax, off in ((top, 0.0 * y), (low, at_runs)):
                ax.errorbar(x, y - off, yerr=e, fmt="o", ms=4, capsize=4, color="tab:red", zorder=3,
                            label="each run's own estimate +- 1 sigma")
                ax.grid(alpha=0.3)
                ax.ticklabel_format(axis="y", useOffset=False, style="plain")
                ax.tick_params(labelsize=8)
            top.set_title("%s [%s]" % (name, units.unit(name)), fontsize=10)
            top.tick_params(labelbottom=False)
            low.set_ylabel("less the fit [%s]" % units.unit(name), fontsize=8)
            low.set_xlabel("temperature, degC", fontsize=9)
        for n_i in range(len(names), rows * cols):
            axes[2 * (n_i // cols)][n_i % cols].set_visible(False)
            axes[2 * (n_i // cols) + 1][n_i % cols].set_visible(False)
        handles, labels = {}, {}
        for ax in (axes[0][0], axes[1][0]):
            for h, label in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(label, h)
        fig.legend(list(handles.values()), list(handles.keys()), loc="lower center", ncol=4, fontsize=9)
        fig.suptitle("%s against temperature: degree-%d polynomial about T0 = %g degC (natural units; lower panels: "
                     "less the fitted polynomial)" % (title[0].upper() + title[1:], thermal["degree"],
                                                      thermal["reference_c"]), fontsize=11)
        fig.tight_layout(rect=(0, 0.5 / (6.4 * rows), 1, 1 - 0.35 / (6.4 * rows)))
        out.append((title, save(fig, folder, "thermal_%s_%s.png" % (sensor, field))))
    return out


def figure_noise(folder):
    path = os.path.join(folder, "noise.json")
    if not os.path.exists(path):
        return None
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import simucal_noise_plot  # the figure of `simucal noise --plot`, drawn once

    out = os.path.join(folder, "figures", "allan_deviation.png")
    simucal_noise_plot.draw(simucal_noise_plot.read(path), path, out)
    return out


# ---------------------------------------------------------------- HTML


def cell(text, **data):
    attrs = "".join(' data-%s="%s"' % (k, html.escape(str(v))) for k, v in data.items())
    return "<td%s>%s</td>" % (attrs, html.escape(text))


def table_calibration(report, units):
    runs = report["runs"]
    stats = report.get("run_to_run")
    head = "<tr><th>parameter</th><th>unit</th>"
    for r in runs:
        head += "<th>%s</th><th>&plusmn; sigma</th>" % html.escape(r["name"])
    if stats:
        head += "<th>mean</th><th>std</th><th>runs differ?</th>"
    head += "</tr>"
    body = []
    for name in units.names:
        u = units.per_si(name)
        row = "<tr><th>%s</th><td class='text'>%s</td>" % (name, html.escape(units.unit(name)))
        for r in runs:
            p = r["parameters"][name]
            sigma = p.get("sigma")
            row += cell(fmt(p["value"] * u), run=r["name"], param=name, key="value")
            row += cell(fmt(sigma * u) if isinstance(sigma, (int, float)) else ("null" if "sigma" in p else ""),
                        run=r["name"], param=name, key="sigma")
        if stats:
            st = stats[name]
            row += cell(fmt(st["mean"] * u), param=name, key="mean")
            row += cell(fmt(st["std"] * u), param=name, key="std")
            differs = st.get("differs_beyond_error_bars")
            row += "<td>%s</td>" % ("" if differs is None else ("<b>yes</b> (%s)" % p_text(st["p_value"])
                                                                 if differs else "no"))
        body.append(row + "</tr>")
    return "<table class='num'>%s%s</table>" % (head, "".join(body))


def table_cross_check(run, units):
    """The paper's Table 1 layout: joint beside both closed-form methods."""
    cf = {t["method"]: t["composed"][-1]["parameters"] for t in run.get("closed_form", []) if t["composed"]}
    head = ("<tr><th rowspan=2>parameter</th><th rowspan=2>unit</th><th colspan=2>joint</th>"
            "<th colspan=3>sequential (vector) method</th><th colspan=3>scalar method</th></tr>"
            "<tr><th>value</th><th>&plusmn; sigma</th><th>value</th><th>d / sigma</th><th>d %</th>"
            "<th>value</th><th>d / sigma</th><th>d %</th></tr>")
    body = []
    for name in units.names:
        u = units.per_si(name)
        p = run["parameters"][name]
        v = p["value"]
        s = p.get("sigma") if isinstance(p.get("sigma"), (int, float)) else float("nan")
        row = "<tr><th>%s</th><td class='text'>%s</td>" % (name, html.escape(units.unit(name)))
        row += cell(fmt(v * u), run=run["name"], param=name, key="joint")
        row += cell(fmt(s * u), run=run["name"], param=name, key="joint_sigma")
        for m in ("sequential", "scalar"):
            if m in cf:
                c = cf[m][name]["value"]
                d = c - v
                row += cell(fmt(c * u), run=run["name"], param=name, key=m)
                big = math.isfinite(s) and s > 0 and abs(d / s) > 3
                row += ("<td class='flag'>%s</td>" if big else "<td>%s</td>") % fmt(d / s if s > 0 else float("nan"), 2)
                row += "<td>%s</td>" % fmt(100.0 * d / abs(v) if v != 0 else float("nan"), 2)
            else:
                row += "<td>n/a</td><td></td><td></td>"
        body.append(row + "</tr>")
    return "<table class='num'>%s%s</table>" % (head, "".join(body))


def banner(report):
    """The verdict first: the campaign's (the worst of its runs', or the joint thermal problem's), then each run's.

    The verdict is decided once, by the library (src/report/verdict.h), and read here from REPORT.json, so the
    console, REPORT.json and this page cannot disagree."""
    verdict = report.get("verdict")
    if verdict is None:
        return "<div class='banner none'>no verdict in REPORT.json (written by an older simucal)</div>"
    out = ["<div class='banner %s'><span data-key='verdict'>verdict: %s</span>" % (verdict, html.escape(verdict))]
    thermal = report.get("thermal") or {}
    if thermal.get("route") == "joint":
        # The joint thermal problem decides the campaign's verdict (each run's own fit holds its parameters
        # constant through its drift): say so before the runs' verdicts, with its fit and the notes on it.
        tfit = thermal.get("fit") or {}
        out.append("<p><b>joint thermal problem</b> (it decides the campaign's verdict): chi-square %.1f for %d "
                   "degrees of freedom, p = %.2g</p><ul>"
                   % (tfit.get("chi_square", float("nan")), tfit.get("degrees_of_freedom", 0),
                      tfit.get("p_value", float("nan"))))
        out.extend("<li>%s</li>" % html.escape(n) for n in thermal.get("notes", [])
                   if n.startswith("failed:") or n.startswith("the campaign's verdict"))
        out.append("</ul>")
    for run in report["runs"]:
        fit = run.get("fit") or {}
        v = fit.get("verdict", "")
        scale = fit.get("sigma_scale", 1.0)
        out.append("<p><b>run %s: <span data-run='%s' data-key='verdict'>%s</span></b>%s</p><ul>"
                   % (html.escape(run["name"]), html.escape(run["name"]), html.escape(v),
                      " (sigmas scaled by <span data-run='%s' data-key='sigma_scale'>%.2f</span>)"
                      % (html.escape(run["name"]), scale) if scale != 1.0 else ""))
        out.extend("<li>%s</li>" % html.escape(r) for r in fit.get("reasons", []))
        out.append("</ul>")
    out.append("</div>")
    return "".join(out)


def table_fit(report):
    """One row a run: chi-square against its degrees of freedom, the noise, notes."""
    head = ("<tr><th>run</th><th>verdict</th><th>chi-square</th><th>degrees of freedom</th><th>chi-square / dof "
            "(1 expected)</th><th>residuals</th><th>white noise used</th><th>ARW, deg/sqrt(h)</th>"
            "<th>VRW, m/s/sqrt(h)</th><th>sample rate, Hz</th><th>notes</th></tr>")
    body = []
    for run in report["runs"]:
        fit = run.get("fit") or {}
        dof = fit.get("degrees_of_freedom", 0)
        notes = list(run.get("notes", []))
        for k, p in run["parameters"].items():
            if p.get("observable") is False:
                notes.append("not observable: %s: %s" % (k, p.get("reason", "")))
        arw = fit.get("arw_rad_sqrt_s")
        vrw = fit.get("vrw_mps_sqrt_s")
        body.append("<tr><th>%s</th><td class='text'>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td>"
                    "<td class='text'>%s</td><td>%s</td><td>%s</td><td>%s</td><td class='text'>%s</td></tr>" % (
                        html.escape(run["name"]), html.escape(fit.get("verdict", "")), fmt(fit.get("chi_square"), 1),
                        dof or "",
                        fmt(fit["chi_square"] / dof, 2) if dof else "", fit.get("residuals", ""),
                        html.escape(fit.get("noise", "")),
                        "%.4g" % (arw * 60.0 * 180.0 / math.pi) if arw else "", "%.4g" % (vrw * 60.0) if vrw else "",
                        "%.4g" % run["sample_rate_hz"] if "sample_rate_hz" in run else "",
                        "<br>".join(html.escape(n) for n in notes) or "none"))
    return "<table class='num'>%s%s</table>" % (head, "".join(body))


def table_truth(report, truth, units):
    """Simulated campaigns: each estimate against the truth, in its sigmas."""
    runs = [r for r in report["runs"] if r["name"] in truth]
    if not runs:
        return ""
    head = "<tr><th rowspan=2>parameter</th><th rowspan=2>unit</th>"
    head += "".join("<th colspan=3>%s</th>" % html.escape(r["name"]) for r in runs) + "</tr><tr>"
    head += "<th>truth</th><th>error</th><th>error / sigma</th>" * len(runs) + "</tr>"
    body = []
    for name in units.names:
        u = units.per_si(name)
        row = "<tr><th>%s</th><td class='text'>%s</td>" % (name, html.escape(units.unit(name)))
        for r in runs:
            t = truth[r["name"]][name]
            p = r["parameters"][name]
            e = p["value"] - t
            s = p.get("sigma") if isinstance(p.get("sigma"), (int, float)) else float("nan")
            big = math.isfinite(s) and s > 0 and abs(e / s) > 3
            row += cell(fmt(t * u), run=r["name"], param=name, key="truth")
            row += "<td>%s</td>" % fmt(e * u)
            row += ("<td class='flag'>%s</td>" if big else "<td>%s</td>") % fmt(e / s if s > 0 else float("nan"), 2)
        body.append(row + "</tr>")
    return ("<p class='cap'>truth.json is present (a simulated campaign): error = estimate minus truth; "
            "|error / sigma| above 3 in red.</p><table class='num'>%s%s</table>" % (head, "".join(body)))


def embed(path, alt):
    with open(path, "rb") as f:
        data = base64.b64encode(f.read()).decode("ascii")
    return "<img alt='%s' data-figure='%s' src='data:image/png;base64,%s'>" % (
        html.escape(alt), html.escape(os.path.basename(path)), data)


STYLE = """
body { font-family: sans-serif; margin: 24px; max-width: 1500px; color: #222; }
h1 { font-size: 22px; } h2 { font-size: 18px; margin-top: 32px; border-bottom: 1px solid #ccc; }
h3 { font-size: 15px; }
table.num { border-collapse: collapse; font-size: 12px; margin: 8px 0 16px 0; }
table.num td, table.num th { border: 1px solid #ccc; padding: 2px 6px; }
table.num td { text-align: right; font-family: monospace; }
table.num th { background: #f2f2f2; text-align: left; }
td.flag { color: #c00; font-weight: bold; }
table.num td.text { text-align: left; font-family: sans-serif; }
div.side { display: flex; flex-wrap: wrap; gap: 0 28px; }
p.cap, figcaption { font-size: 13px; color: #444; max-width: 1100px; }
img { max-width: 100%; border: 1px solid #ddd; }
figure { margin: 12px 0 28px 0; }
div.banner { padding: 8px 16px; margin: 12px 0 20px 0; border: 2px solid; font-size: 14px; }
div.banner > span { font-size: 20px; font-weight: bold; }
div.banner ul { margin: 2px 0 8px 0; font-size: 13px; }
div.banner.ok { border-color: #2a7; background: #effaf3; }
div.banner.misfit { border-color: #d90; background: #fff8e6; }
div.banner.failed { border-color: #c00; background: #fdecec; }
div.banner.none { border-color: #999; }
"""


def main():
    if len(sys.argv) != 2:
        fail("usage: simucal_report.py REPORT_DIR")
    folder = sys.argv[1]
    try:
        with open(os.path.join(folder, "REPORT.json")) as f:
            report = json.load(f)
        units = Units(os.path.join(folder, "units.csv"))
    except (OSError, ValueError, KeyError) as e:
        fail("cannot read the report folder %s: %s" % (folder, e))
    os.makedirs(os.path.join(folder, "figures"), exist_ok=True)

    figures = []  # (section, path, caption)

    def add(section, path, caption):
        if path:
            figures.append((section, path, caption))

    add("Residuals", figure_residuals(report, folder),
        "Every static mean (accelerometers, gyros) and every turn of each run: the joint fit's residual divided by "
        "the sigma of that measurement's white noise (VRW/sqrt(T) for a static of T seconds, ARW sqrt(T) for a "
        "turn). Points beyond the dashed 3-sigma lines are outliers or model errors (drift, a knock on the bench).")
    add("Run to run", figure_run_to_run(report, units, folder),
        "Each parameter of each run with its 1-sigma error bar from the joint covariance; the dashed line is the "
        "inverse-variance weighted mean. A red title: the runs differ beyond their error bars (chi-square "
        "p < 0.1 %).")
    add("Convergence", figure_convergence(folder, units),
        "How far each closed-form method is from the joint solution after each iteration, in joint sigmas (root "
        "mean square over the runs). Below the dotted line the closed-form estimate agrees with the joint one "
        "within its error bar. The number of iterations is calibrate's --iterations (2, the paper's, by default; "
        "--iterations 5 shows more).")
    for run in report["runs"]:
        add("Correlation", figure_correlation(run, folder),
            "Correlation coefficients of the 21 parameters of run %s from the joint covariance; blocks: "
            "accelerometer bias, scale, angles, gyro bias, scale, angles. Strong correlations show which "
            "parameters the plan separates poorly." % run["name"])
    add("Study", figure_study(folder, units),
        "Relative error of each parameter group (worst axis) of the closed-form methods after iterations 1 "
        "(dashed) and 2 (solid) against the table's roughness, from simulated campaigns, with the analytic "
        "prediction (x).")
    add("Consistency", figure_normalized_errors(folder, units),
        "Histogram of (joint estimate - truth) / joint sigma over simulated campaigns, against the standard "
        "normal density: a wider histogram means optimistic sigmas.")

    thermal = report.get("thermal")
    for title, path in figures_thermal(report, units, folder):
        fit = thermal.get("fit", {})
        dof = fit.get("degrees_of_freedom", 0)
        add("Thermal model", path,
            "The %s as polynomials in temperature of degree %d about T0 = %g degC, fitted jointly over the runs' "
            "estimates and their full covariances (REPORT.json \"thermal\"); the band is the 1-sigma of the "
            "polynomial at each temperature, from the covariance of its coefficients, drawn in the lower panel of "
            "each parameter, which shows everything less the fitted polynomial. Points: each run's own estimate "
            "with its 1-sigma error bar at the run's temperature%s%s."
            % (title, thermal["degree"], thermal["reference_c"],
               "; dashed: the true polynomial of the simulated unit (truth.json)"
               if os.path.exists(os.path.join(folder, "thermal_truth.csv")) else "",
               "; the runs about the polynomials: chi-square %.1f for %d degrees of freedom (%s)"
               % (fit["chi_square"], dof, p_text(fit["p_value"])) if dof else ""))

    add("Noise", figure_noise(folder),
        "Allan deviation of each channel of the static log that characterised the unit (NOISE.json of "
        "campaign.yaml imu.noise_json, simucal noise) with its confidence band, each fitted term as a line of "
        "its slope and the fitted values in the legend. The calibration whitened with its white noise N and "
        "took the bias instability from its flicker floor (docs/formats.md).")

    title = "simucal calibration report"
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>%s</title><style>%s</style></head><body>"
             % (title, STYLE)]
    parts.append("<h1>%s</h1>" % title)
    parts.append(banner(report))
    parts.append("<p>campaign <b>%s</b>, method <b>%s</b>, %d run(s). Natural units: accelerometer biases in ug "
                 "(micro-g, 9.80665e-6 m/s^2), gyro biases in deg/h, scale factors in ppm, axis angles in arcsec. "
                 "REPORT.json beside this file holds the same values in SI units.</p>"
                 % (html.escape(report.get("campaign", "")), html.escape(report.get("method", "")),
                    len(report["runs"])))
    parts.append("<h2>Calibration</h2>")
    parts.append("<p class='cap'>The 21 parameters of every run with their 1-sigma uncertainty (joint "
                 "covariance, white noise assumed; a misfit run's sigmas scaled by its sigma_scale)%s.</p>"
                 % ("; mean and standard deviation over the runs" if report.get("run_to_run") else ""))
    parts.append(table_calibration(report, units))
    parts.append("<h2>Fit</h2>")
    parts.append(table_fit(report))
    truth_path = os.path.join(folder, "truth.json")
    if os.path.exists(truth_path):
        with open(truth_path) as f:
            truth = json.load(f).get("runs", {})
        parts.append("<h2>Against the truth</h2>")
        parts.append(table_truth(report, truth, units))
    parts.append("<h2>Cross-check of methods (the paper's Table 1 layout)</h2>")
    parts.append("<p class='cap'>d = closed-form minus joint; d / sigma in units of the joint sigma (red above 3), "
                 "d %% relative to the joint value (large where the value itself is near zero: read d / sigma "
                 "there). Closed-form methods after %d iteration(s).</p>" % max(
                     [len(t["composed"]) for r in report["runs"] for t in r.get("closed_form", [])] or [0]))
    parts.append("<div class='side'>")
    for run in report["runs"]:
        if run.get("closed_form"):
            parts.append("<div><h3>run %s</h3>%s</div>" % (html.escape(run["name"]), table_cross_check(run, units)))
        else:
            parts.append("<p>run %s: no closed-form estimate to compare with (the closed-form methods need the "
                         "turntable plan's attitudes and turns).</p>" % html.escape(run["name"]))
    parts.append("</div>")
    section = None
    for sec, path, caption in figures:
        if sec != section:
            parts.append("<h2>%s</h2>" % html.escape(sec))
            section = sec
        parts.append("<figure>%s<figcaption>%s</figcaption></figure>" % (embed(path, sec), html.escape(caption)))
    parts.append("</body></html>\n")
    tmp = os.path.join(folder, "report.html.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(parts))
    os.replace(tmp, os.path.join(folder, "report.html"))


if __name__ == "__main__":
    main()
