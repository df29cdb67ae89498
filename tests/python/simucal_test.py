#!/usr/bin/env python3
"""The Python module (python/) against the command line it shares its library with.

Run by ctest (python_module_test) with build/python on PYTHONPATH,
SIMUCAL_BINARY the simucal binary and the source tree as working folder.
"""

import copy
import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

import simucal

BINARY = os.environ["SIMUCAL_BINARY"]
DATASET = "datasets/nav_1p5deg"  # relative, as the CLI is given it: REPORT.json's "campaign" is that text

# A 16-bit style conversion, as `simulate --gyro_unit counts --acc_unit counts` defaults to.
NOMINAL = {"gyro_offset": [32768, 32768, 32768], "gyro_scale": [4770, 4770, 4770],
           "acc_offset": [32768, 32768, 32768], "acc_scale": [414, 414, 414]}


def cli(*args):
    r = subprocess.run([BINARY, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"simucal {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r.stdout


def without_arrays(report):
    """The report dict with the module's numpy keys left out: REPORT.json's content."""
    def plain(run):
        return {k: v for k, v in run.items() if k not in simucal.ARRAY_KEYS}
    out = dict(report, runs=[plain(r) for r in report["runs"]])
    if "pooled" in report:
        out["pooled"] = dict(report["pooled"], runs=[plain(r) for r in report["pooled"]["runs"]])
    return out


def imu_csv_lines(path):
    """The header and sample lines of an imu.csv (comment lines left out)."""
    with open(path, encoding="utf-8") as f:
        lines = [line for line in f.read().splitlines() if line and not line.startswith("#")]
    return lines[0], lines[1:]


def read_imu_csv(path):
    """imu.csv as (header line, N x 7 array)."""
    header, lines = imu_csv_lines(path)
    return header, np.array([[float(x) for x in line.split(",")] for line in lines])


def csv_lines(samples):
    """Sample rows as WriteImuCsv prints them: t with 6 decimals, values with 12 digits."""
    return [",".join(["%.6f" % row[0]] + ["%.12g" % x for x in row[1:]]) for row in samples]


class BundledDataset(unittest.TestCase):
    """calibrate on datasets/nav_1p5deg gives the CLI's REPORT.json, for every method."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.campaign = simucal.load_campaign(DATASET)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def compare_with_cli(self, method, *flags, **options):
        path = os.path.join(self.tmp.name, f"REPORT_{method}.json")
        cli("calibrate", "--campaign", DATASET, "--method", method, "--out", path, "--quiet", *flags)
        with open(path, encoding="utf-8") as f:
            expected = json.load(f)
        report = simucal.calibrate(self.campaign, method, **options)
        # Every key and number of REPORT.json, to the digits it prints (both
        # are the text of ReportJsonText; JSON numbers read back exactly).
        self.assertEqual(without_arrays(report), expected)
        for run in report["runs"]:
            params = run["parameters"]
            values = [params[name]["value"] for name in simucal.PARAMETERS]
            sigmas = [params[name].get("sigma") for name in simucal.PARAMETERS]
            np.testing.assert_array_equal(run["values"], values)
            np.testing.assert_array_equal(run["sigmas"], np.array(sigmas, dtype=float))
        return report

    def test_joint_matches_cli(self):
        report = self.compare_with_cli("joint")
        self.assertEqual([r["name"] for r in report["runs"]], self.campaign.runs)
        for run in report["runs"]:
            cov = run["covariance"]
            self.assertEqual(cov.shape, (21, 21))
            # The covariance is the correlation scaled by the sigmas: its
            # diagonal gives them back to rounding (1e-12 relative).
            np.testing.assert_allclose(np.sqrt(np.diag(cov)), run["sigmas"], rtol=1e-12)
            np.testing.assert_allclose(cov, cov.T, rtol=1e-12)
            self.assertGreater(run["fit"]["degrees_of_freedom"], 0)

    def test_sequential_matches_cli(self):
        report = self.compare_with_cli("sequential", "--run", "run01", run="run01")
        run = report["runs"][0]
        self.assertEqual(len(run["iterations"]), 2)
        self.assertIsNone(run["covariance"])
        self.assertTrue(np.isnan(run["sigmas"]).all())  # the closed-form methods give no sigma

    def test_scalar_matches_cli(self):
        self.compare_with_cli("scalar", "--run", "run02", "--iterations", "1", run="run02", iterations=1)

    def test_read_report_equals_calibrate(self):
        path = os.path.join(self.tmp.name, "REPORT_read.json")
        cli("calibrate", "--campaign", DATASET, "--run", "run03", "--out", path, "--quiet")
        read = simucal.read_report(path)
        fresh = simucal.calibrate(DATASET, run="run03")
        self.assertEqual(without_arrays(read), without_arrays(fresh))
        for key in simucal.ARRAY_KEYS:
            np.testing.assert_array_equal(read["runs"][0][key], fresh["runs"][0][key])

    def test_bad_input_names_the_problem(self):
        with self.assertRaisesRegex(simucal.InputError, "method must be joint, sequential or scalar, not 'best'"):
            simucal.calibrate(self.campaign, "best")
        with self.assertRaisesRegex(simucal.InputError, "lists no such run .its runs: run01, run02, run03"):
            simucal.calibrate(self.campaign, run="run9")
        with self.assertRaisesRegex(simucal.InputError, "no_such_folder: campaign folder does not exist"):
            simucal.load_campaign(os.path.join(self.tmp.name, "no_such_folder"))


class CountsCampaign(unittest.TestCase):
    """A campaign logged in raw counts: apply from Python equals the CLI's, and gives SI."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = os.path.join(cls.tmp.name, "counts")
        # Rate samples at 20 Hz, short steps: about a second to calibrate.
        cls.campaign = simucal.simulate(cls.dir, seed=15, output="rate", rate_hz=20, static_s=20, turn_s=10,
                                        move_s=5, gyro_unit="counts", acc_unit="counts", nominal=NOMINAL)
        cls.report_path = os.path.join(cls.tmp.name, "REPORT.json")
        cli("calibrate", "--campaign", cls.dir, "--out", cls.report_path, "--quiet")
        cls.report = simucal.read_report(cls.report_path)
        cls.imu_path = os.path.join(cls.dir, "run01", "imu.csv")
        cls.header, cls.raw = read_imu_csv(cls.imu_path)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_report_records_the_counts(self):
        self.assertEqual(self.report["units"]["gyro_unit"], "counts")
        self.assertEqual(self.report["units"]["nominal"]["acc_scale"], [414, 414, 414])
        # The log really is counts: through the nominal conversion its
        # specific force is g (to the unit's errors, 1e-3 of it).
        acc_si = (self.raw[:, 4:7] - NOMINAL["acc_offset"]) / NOMINAL["acc_scale"]
        g = self.campaign.site["gravity_mps2"]
        self.assertAlmostEqual(np.median(np.linalg.norm(acc_si, axis=1)) / g, 1.0, delta=1e-2)

    def test_apply_equals_cli(self):
        for out_units in ("si", "input"):
            with self.subTest(out_units=out_units):
                out = os.path.join(self.tmp.name, f"corrected_{out_units}.csv")
                cli("apply", "--calibration", self.report_path, "--in", self.imu_path, "--out", out,
                    "--out_units", out_units)
                header, expected = imu_csv_lines(out)
                self.assertEqual(header, self.header)
                self.assertEqual(len(expected), len(self.raw))
                # From the dict and from the file: the same numbers, to every digit the CLI prints.
                for report in (self.report, self.report_path):
                    corrected = simucal.apply(report, self.raw, out_units=out_units)
                    self.assertEqual(csv_lines(corrected), expected)
                    np.testing.assert_array_equal(corrected[:, 0], self.raw[:, 0])

    def test_apply_recovers_si_in_the_statics(self):
        si = simucal.apply(self.report, self.raw)
        g = self.campaign.site["gravity_mps2"]
        run = self.report["runs"][0]
        sig = dict(zip(simucal.PARAMETERS, run["sigmas"]))
        vrw_mps_sqrt_s = run["fit"]["vrw_mps_sqrt_s"]
        t = si[:, 0]
        checked = 0
        statics = {step for step, kind in self.campaign.plan if kind == "static"}
        for step, t0, t1 in self.campaign.segments("run01"):
            if step not in statics:
                continue
            inside = (t > t0) & (t <= t1)
            f = si[inside, 4:7].mean(axis=0)
            # |f| = g to the mean's white noise (vrw / sqrt(T)) and the
            # calibration's own error (largest bias sigma, g times the
            # largest scale sigma); 5 sigma of their sum in quadrature.
            sigma = math.sqrt((vrw_mps_sqrt_s / math.sqrt(t1 - t0)) ** 2
                              + max(sig[f"acc_bias_{a}"] for a in "xyz") ** 2
                              + (g * max(sig[f"acc_scale_{a}"] for a in "xyz")) ** 2)
            self.assertLess(abs(np.linalg.norm(f) - g), 5 * sigma, step)
            checked += 1
        self.assertGreaterEqual(checked, 9)

    def test_joint_recovers_the_truth(self):
        # In memory (the Campaign simulate returned) as from the folder.
        report = simucal.calibrate(self.campaign)
        self.assertEqual(without_arrays(report), without_arrays(self.report))
        run = report["runs"][0]
        truth = self.campaign.truth["run01"]
        ok = run["sigmas"] > 0
        self.assertTrue(ok.all())
        # The deviations from the nominal conversion, within 4.5 sigma for
        # each of the 21 (P(any beyond) about 21 x 7e-6 for a correct sigma).
        z = (run["values"] - truth) / run["sigmas"]
        self.assertLess(np.abs(z).max(), 4.5, dict(zip(simucal.PARAMETERS, np.round(z, 2))))

    def test_apply_refuses_bad_samples(self):
        with self.assertRaisesRegex(simucal.InputError, "an N x 7 array is needed"):
            simucal.apply(self.report, self.raw[:, :6])
        bad = self.raw[:10].copy()
        bad[5, 0] = bad[4, 0]
        with self.assertRaisesRegex(simucal.InputError, "row 5: t is not after the row before"):
            simucal.apply(self.report, bad)
        with self.assertRaisesRegex(simucal.InputError, "kind .rate or increment. is needed"):
            simucal.apply(self.report, self.raw, in_units="si")
        with self.assertRaisesRegex(simucal.InputError, "has no run 'run7'"):
            simucal.apply(self.report, self.raw, run="run7")

    def test_apply_refuses_a_failed_run_unless_allowed(self):
        failed = copy.deepcopy(self.report)
        failed["runs"][0]["fit"]["verdict"] = "failed"
        failed["runs"][0]["fit"]["reasons"] = ["gross mismatch: the residuals are 12 times the white noise (RMS)"]
        with self.assertRaisesRegex(simucal.InputError, "run 'run01' has verdict failed .gross mismatch: the "
                                                        "residuals are 12 times the white noise .RMS..: its "
                                                        "parameters are not to be trusted.*allow_failed=True"):
            simucal.apply(failed, self.raw)
        # Allowed, the numbers are those of the run as it is.
        np.testing.assert_array_equal(simucal.apply(failed, self.raw, allow_failed=True),
                                      simucal.apply(self.report, self.raw))


class ThermalCampaign(unittest.TestCase):
    """A simulated three-soak campaign (temp_c columns): thermal_degree gives the CLI's REPORT.json "thermal"."""

    def test_thermal_degree_matches_cli(self):
        with tempfile.TemporaryDirectory() as tmp:
            folder = os.path.join(tmp, "soaks")
            cli("simulate", "--out", folder, "--temperatures_c", "-20,10,40", "--thermal_true_degree", "1",
                "--rate_hz", "20", "--static_s", "10", "--turn_s", "5", "--move_s", "2", "--output", "rate",
                "--spread_bias", "0", "--spread_other", "0")
            path = os.path.join(tmp, "REPORT.json")
            cli("calibrate", "--campaign", folder, "--thermal_degree", "1", "--out", path, "--quiet")
            with open(path, encoding="utf-8") as f:
                expected = json.load(f)
            report = simucal.calibrate(folder, thermal_degree=1)
            self.assertEqual(report["thermal"], expected["thermal"])
            self.assertEqual(report["thermal"]["reference_c"], 10)
            self.assertIn("acc_bias_x_tc1", report["thermal"]["parameters"])
            with self.assertRaisesRegex(simucal.InputError, "a polynomial of degree 3 needs 4 distinct temperatures"):
                simucal.calibrate(folder, thermal_degree=3)
            # apply at each sample's temperature: the CLI's numbers to every printed digit.
            imu = os.path.join(folder, "run02", "imu.csv")
            out = os.path.join(tmp, "corrected.csv")
            cli("apply", "--calibration", path, "--thermal", "--in", imu, "--out", out)
            header, expected = imu_csv_lines(out)
            self.assertTrue(header.endswith(",temp_c"))
            _, raw = read_imu_csv(imu)
            self.assertEqual(raw.shape[1], 8)
            corrected = simucal.apply(path, raw, thermal=True)
            self.assertEqual(csv_lines(corrected), [",".join(line.split(",")[:7]) for line in expected])
            with self.assertRaisesRegex(simucal.InputError, "an N x 8 array is needed"):
                simucal.apply(path, raw[:, :7], thermal=True)
            # A temperature in kelvin is refused as the CLI refuses it in imu.csv, in the same words
            # (before: used as 300 degC).
            kelvin = raw.copy()
            kelvin[3, 7] = 300.0
            with open(imu, encoding="utf-8") as f:
                lines = f.read().splitlines()
            first = next(i for i, line in enumerate(lines) if line and line[0].isdigit())
            fields = lines[first + 3].split(",")
            fields[7] = "300"
            lines[first + 3] = ",".join(fields)
            hot = os.path.join(tmp, "kelvin.csv")
            with open(hot, "w", encoding="utf-8") as f:
                f.write("\n".join(lines) + "\n")
            r = subprocess.run([BINARY, "apply", "--calibration", path, "--thermal", "--in", hot, "--out",
                                os.path.join(tmp, "k_out.csv")], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn(f"{hot}:{first + 4}: column 'temp_c': 300 degC is beyond any IMU's operating temperature",
                          r.stderr)
            cli_text = r.stderr.strip().split(f"{hot}:{first + 4}: ", 1)[1]
            with self.assertRaises(simucal.InputError) as raised:
                simucal.apply(path, kelvin, thermal=True)
            self.assertEqual(str(raised.exception), "samples: row 3: " + cli_text)
            # Beyond the calibrated range (soaks -20 .. 40 degC, 6 degC either side): refused unless
            # allow_extrapolation=True, as apply --thermal --allow_extrapolation.
            self.assertEqual(len(report["thermal"]["range_c"]), 2)
            self.assertAlmostEqual(report["thermal"]["range_c"][0], -20, delta=0.1)
            far = raw.copy()
            far[2, 7] = 120.0
            with self.assertRaisesRegex(simucal.InputError, "^samples: row 2: column 'temp_c': 120 degC is outside the "
                                                            "temperatures the thermal calibration of .* was made over, "
                                                            "-20.*allow_extrapolation=True to correct"):
                simucal.apply(path, far, thermal=True)
            self.assertEqual(simucal.apply(path, far, thermal=True, allow_extrapolation=True).shape, (len(raw), 7))
            two = np.hstack([raw, raw[:, 7:8]])
            two[5, 8] = -300.0
            with self.assertRaisesRegex(simucal.InputError, "^samples: row 5: column 'temp_acc_c': -300 degC is below "
                                                            "absolute zero"):
                simucal.apply(path, two, thermal=True)

    def test_ramp_campaign_matches_cli(self):
        """simulate's temperature profile arguments write what the flags write; the joint route's report too."""
        with tempfile.TemporaryDirectory() as tmp:
            flags = ["--rate_hz", "20", "--static_s", "10", "--turn_s", "5", "--move_s", "2", "--output", "rate",
                     "--spread_bias", "0", "--spread_other", "0", "--preset", "nav"]
            folder = os.path.join(tmp, "cli")
            cli("simulate", "--out", folder, "--temperatures_c", "-20,40", "--ramp_c_per_min", "10,-10",
                "--thermometer_lag_s", "2", "--settle_from_c", "0", "--settle_tau_s", "30", "--overshoot", "0.1",
                *flags)
            py = os.path.join(tmp, "py")
            simucal.simulate(py, temperatures_c=[-20, 40], ramp_c_per_min=[10, -10], thermometer_lag_s=2,
                             settle_from_c=0, settle_tau_s=30, overshoot=0.1, rate_hz=20, static_s=10, turn_s=5,
                             move_s=2, output="rate", spread_bias=0, spread_other=0, preset="nav")
            for name in ("run01/imu.csv", "run02/imu.csv", "truth.json", "campaign.yaml"):
                with open(os.path.join(folder, name), encoding="utf-8") as a, \
                        open(os.path.join(py, name), encoding="utf-8") as b:
                    self.assertEqual(a.read(), b.read(), name)
            path = os.path.join(tmp, "REPORT.json")
            cli("calibrate", "--campaign", folder, "--thermal_degree", "2", "--thermal_route", "joint", "--out", path,
                "--quiet")
            with open(path, encoding="utf-8") as f:
                expected = json.load(f)
            report = simucal.calibrate(folder, thermal_degree=2, thermal_route="joint")
            self.assertEqual(report["thermal"], expected["thermal"])
            self.assertEqual(report["thermal"]["route"], "joint")


if __name__ == "__main__":
    unittest.main()
