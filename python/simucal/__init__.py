"""simucal from Python: the library behind the simucal command line.

    import simucal
    report = simucal.calibrate("datasets/nav_1p5deg", method="joint")
    run = report["runs"][0]
    run["parameters"]["acc_bias_x"]        # {"value": ..., "sigma": ...} as in REPORT.json
    run["values"], run["sigmas"]           # numpy, simucal.PARAMETERS order
    run["covariance"]                      # 21 x 21 numpy (joint), NaN where a sigma is null
    corrected = simucal.apply(report, samples, run="run01")   # N x 7 numpy

A report is what REPORT.json holds, as a dict (json.load of the file
`simucal calibrate` writes for the same campaign and options: the same
text, from the same code), plus numpy arrays in every run (and every
pooled run): "values" and "sigmas" (21, NaN where the method gives no
sigma or it is null) and "covariance" (21 x 21, joint only, else None),
in the order of simucal.PARAMETERS. The fit statistics (runs[].fit:
chi_square, degrees_of_freedom, ...), the observability of each parameter
("observable", "reason") and the method's notes (runs[].notes) are REPORT.json's.

Bad input raises simucal.InputError (a ValueError) with the command line's
message; a numerical failure on accepted input simucal.NumericalError.
The module is built by the normal build into build/python/ (put that on
PYTHONPATH), for the Python it was configured with (Debian's /usr/bin/python3).
"""

import json
import os

import numpy as np

from . import _core
from ._core import Campaign, InputError, NumericalError

__all__ = ["PARAMETERS", "Campaign", "InputError", "NumericalError", "load_campaign", "calibrate",
           "read_report", "apply", "simulate"]

# The 21 parameters (method.md section 3), the order of every numpy array.
PARAMETERS = tuple(_core.parameter_names())

# The keys this module adds to each run of a report; the rest is REPORT.json.
ARRAY_KEYS = ("values", "sigmas", "covariance")

# Verdict (issue 13, src/report/verdict): runs[].fit.verdict ("ok", "misfit",
# "failed"), runs[].fit.reasons and the campaign-wide "verdict"
# (contract.md "Extensions") come with REPORT.json's text once the report
# writes them; a Python accessor, if one is wanted, belongs here.


def load_campaign(campaign_dir, cache_dir=""):
    """A campaign folder read as `simucal calibrate --campaign` reads it.

    Returns a simucal.Campaign: .dir, .runs (names), .kind ("rate" or
    "increment"), .units (the samples' units on disk), .site, .plan (the
    steps as (id, "static" or "rotation"), None for a handheld session),
    .truth (run name -> 21 numpy values, or None), .samples(run) (N x 7
    numpy: t and the six columns, converted to SI) and .segments(run)
    (list of (step, t_start, t_end), or None). cache_dir: the binary cache
    of parsed logs (--cache_dir).
    """
    campaign, _warnings = _core.load_campaign(os.fspath(campaign_dir), os.fspath(cache_dir))
    return campaign


def _with_arrays(report, arrays):
    runs, pooled = arrays
    for run, extra in zip(report["runs"], runs):
        run.update(extra)
    for run, extra in zip(report.get("pooled", {}).get("runs", []), pooled):
        run.update(extra)
    return report


def calibrate(campaign, method="joint", *, run="", iterations=2, pooled=False, robust_loss=0.0, threads=2,
              scalar_all_statics=False, scalar_programmed=False, programmed_azimuth=False,
              series_in_direct=False, cache_dir="", thermal_degree=0, thermal_route="auto", thermal_tdot=False):
    """Calibrates a campaign as `simucal calibrate` does; returns the report dict.

    campaign: a folder (str or path) or a Campaign from load_campaign or
    simulate. method: "joint", "sequential" or "scalar". The keyword
    arguments are the calibrate flags of the same names (--run,
    --iterations, --pooled, --robust_loss, --threads, ...); the
    segmentation and gap options keep their defaults. thermal_degree: 0
    (none), 1, 2, 3 or "auto", the thermal model over the runs (the
    report's "thermal"; the runs' temperatures come from the logs' temp_c
    columns or campaign.yaml, as for the command line), or a degree per
    group ("acc_bias=3,gyro_bias=auto,other=1"); thermal_route "auto",
    "runs" or "joint" and thermal_tdot (gyro_bias_i_tdot) as the flags.
    """
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign, cache_dir)
    text, _tables, arrays = _core.calibrate(campaign, method, run, iterations, pooled, robust_loss, threads,
                                            scalar_all_statics, scalar_programmed, programmed_azimuth,
                                            series_in_direct, str(thermal_degree), thermal_route, thermal_tdot)
    return _with_arrays(json.loads(text), arrays)


def read_report(path):
    """A REPORT.json file as the dict calibrate returns (with its arrays)."""
    path = os.fspath(path)
    with open(path, encoding="utf-8") as f:
        text = f.read()
    return _with_arrays(json.loads(text), _core.report_arrays(text, path))


def _report_text(report):
    """A report dict as REPORT.json text (the arrays this module adds left out)."""
    def plain(run):
        return {k: v for k, v in run.items() if k not in ARRAY_KEYS}
    out = dict(report)
    out["runs"] = [plain(r) for r in report["runs"]]
    if "pooled" in report:
        out["pooled"] = dict(report["pooled"], runs=[plain(r) for r in report["pooled"].get("runs", [])])
    return json.dumps(out)


def apply(report, samples, *, run="", kind=None, in_units=None, out_units="si", campaign="", thermal=False,
          allow_failed=False, allow_extrapolation=False):
    """Corrects samples with a calibration, as `simucal apply` does.

    report: a report dict (calibrate, read_report) or a REPORT.json path.
    samples: N x 7 array of the campaign's sample columns: t, then gx gy gz
    ax ay az (rate) or dthx dthy dthz dvx dvy dvz (increment), in the units
    the calibration was made against (REPORT.json "units": raw counts
    through the nominal conversion, deg/s, g ...) or, with in_units="si",
    in SI. run: the report's run (empty: its only run). kind: "rate" or
    "increment" (default: the report's units.output). out_units: "si" or
    "input" (back in the units read). campaign: a campaign folder whose
    campaign.yaml gives the units of a report that records none.
    thermal: correct each sample with the report's thermal calibration at
    its own temperature (`simucal apply --thermal`); samples are then
    N x 8 (temp_c last) or N x 9 (temp_gyro_c, temp_acc_c).
    allow_failed: use a run (or thermal calibration) whose verdict is
    failed; without it such a calibration raises InputError.
    allow_extrapolation: with thermal, correct samples whose temperature is
    beyond the calibrated range (REPORT.json thermal.range_c, with the
    larger of 5 degC and 10 % of the range either side); without it such a
    sample raises InputError naming its row.
    Returns a new N x 7 numpy array (t unchanged).
    """
    if out_units not in ("si", "input"):
        raise InputError(f"out_units must be si or input, not '{out_units}'")
    if in_units not in (None, "", "si"):
        raise InputError(f"in_units must be None (the calibration's units) or si, not '{in_units}'")
    if isinstance(report, dict):
        text, origin = _report_text(report), "report"
    else:
        origin = os.fspath(report)
        with open(origin, encoding="utf-8") as f:
            text = f.read()
    in_si = in_units == "si"
    return _core.apply(text, origin, np.asarray(samples, dtype=np.float64), run, kind or "", in_si,
                       "" if in_si else os.fspath(campaign), out_units == "input", bool(thermal),
                       bool(allow_failed), bool(allow_extrapolation))


def simulate(out, **options):
    """Writes a simulated campaign into folder `out`, as `simucal simulate` does; returns it loaded.

    options: the simulate flags of the same names (runs, seed, preset,
    rate_hz, output, static_s, turn_s, move_s, pad_s, roughness_deg,
    turn_axis_roughness_deg, turn_angle_rel, arw_deg_sqrt_h,
    vrw_mps_sqrt_h, noise_free, spread_bias, spread_other,
    bias_instability_acc_ug, bias_instability_gyro_deg_h, bias_tau_s,
    latitude_deg, height_m, gravity_mps2, plan (a plan.yaml path),
    gyro_unit, acc_unit, gzip) and nominal, a dict as campaign.yaml's
    imu.nominal (gyro_offset, gyro_scale, acc_offset, acc_scale: 3 numbers
    each; required for counts). Thermal campaigns (issue 17), as the flags:
    temperatures_c (a list, one a run; runs defaults to its length),
    thermal_true_degree, thermal_magnitude, thermometer_noise_c,
    ramp_c_per_min (a list: one rate, or one a run), settle_from_c,
    settle_tau_s, overshoot, thermometer_lag_s, gyro_bias_tdot.
    """
    out = os.fspath(out)
    for key in ("temperatures_c", "ramp_c_per_min"):
        if key in options:
            options[key] = [float(x) for x in options[key]]
    if "temperatures_c" in options and "runs" not in options:
        options["runs"] = len(options["temperatures_c"])
    if "plan" in options:
        options["plan"] = os.fspath(options["plan"] or "")
    _core.simulate(out, **options)
    return load_campaign(out)
