#!/usr/bin/env python3
"""The issue 18 speed table: two simucal binaries, the same campaigns, back to back.

usage: bench/issue18_table.py BEFORE AFTER [--work DIR] [--repeats N] [--big]

BEFORE and AFTER are simucal binaries (e.g. a worktree's build/simucal at
an older commit and build/simucal). The campaigns are written once, by
AFTER, into --work (default /tmp/simucal_issue18):
  C100   simulate --rate_hz 100 --static_s 30 --turn_s 20 --move_s 10 (94 k samples, 11 MB)
  XSENS  import-imutk of ../shared/datasets/xsens-imutk (the handheld refit)
  BIG    simulate --rate_hz 1000 --static_s 300 --turn_s 20 --move_s 10 (6.6 M samples, 800 MB; --big)
Every command runs N times (default 15; BIG 3, consistency 3), the two
binaries interleaved, so that both see the same load. Figures: process CPU
(user + sys of the child, os.wait4) and wall, the minimum over the repeats
(the least disturbed run) and the median. Prints a Markdown table.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
XSENS = os.path.join(SOURCE, "..", "shared", "datasets", "xsens-imutk")


def run_once(cmd, ok=(0, 5)):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=SOURCE)
    _, status, ru = os.wait4(p.pid, 0)
    wall = 1e3 * (time.perf_counter() - t0)
    rc = os.waitstatus_to_exitcode(status)
    if rc not in ok:  # 5: the verdict plausible
        sys.exit("failed (exit %d): %s" % (rc, " ".join(cmd)))
    return 1e3 * (ru.ru_utime + ru.ru_stime), wall


def measure(binaries, args, repeats):
    out = {b: ([], []) for b in binaries}
    ok = (2,) if args == ["xx"] else (0, 5)  # an unknown command exits 2
    for _ in range(repeats):
        for b in binaries:
            cpu, wall = run_once([b] + args, ok)
            out[b][0].append(cpu)
            out[b][1].append(wall)
    return out


def cell(cpu, wall, per=1.0, two_cores=False):
    c, w = min(cpu) / per, min(wall) / per
    cm = statistics.median(cpu) / per
    text = "%.1f ms CPU (median %.1f), %.1f wall" % (c, cm, w)
    if two_cores:
        text += "; %.1f on 2 cores" % (c / 2.0)
    return text


def make(after, work, big):
    def ensure(name, cmd):
        path = os.path.join(work, name)
        if not os.path.isdir(path):
            subprocess.run([after] + cmd + ["--out", path], check=True, stdout=subprocess.DEVNULL, cwd=SOURCE)
        return path
    os.makedirs(work, exist_ok=True)
    c100 = ensure("c100", ["simulate", "--rate_hz", "100", "--static_s", "30", "--turn_s", "20", "--move_s", "10"])
    xsens = ensure("xsens", ["import-imutk", "--acc", os.path.join(XSENS, "xsens_acc.mat"),
                             "--gyro", os.path.join(XSENS, "xsens_gyro.mat"), "--gravity_mps2", "9.81744"])
    big_dir = None
    if big:
        big_dir = ensure("big", ["simulate", "--rate_hz", "1000", "--static_s", "300", "--turn_s", "20",
                                 "--move_s", "10"])
    return c100, xsens, big_dir


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--work", default="/tmp/simucal_issue18")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--big", action="store_true", help="also the 800 MB log (written once, 0.8 GB of disk)")
    a = ap.parse_args()
    before, after = os.path.abspath(a.before), os.path.abspath(a.after)
    c100, xsens, big = make(after, a.work, a.big)
    out = os.path.join(a.work, "out.json")
    rows = [
        ("`calibrate --campaign C100 --threads 1`", "< 60 ms", ["calibrate", "--campaign", c100, "--threads", "1",
                                                              "--out", out], a.repeats, 1.0, False),
        ("`calibrate --campaign C100` (2 threads)", "", ["calibrate", "--campaign", c100, "--out", out],
         a.repeats, 1.0, False),
        ("`calibrate --campaign XSENS` (handheld refit)", "< 0.1 s", ["calibrate", "--campaign", xsens,
                                                                    "--out", out], a.repeats, 1.0, False),
        ("`simucal xx` (start-up alone: an unknown command)", "", ["xx"], a.repeats, 1.0, False),
        ("`plan evaluate --unit datasets/units/nav.yaml --threads 1`", "< 1 s",
         ["plan", "evaluate", "--unit", "datasets/units/nav.yaml", "--threads", "1"], 3, 1.0, False),
        ("`plan require --unit datasets/units/nav.yaml --target datasets/targets/nav.yaml`", "< 5 s",
         ["plan", "require", "--unit", "datasets/units/nav.yaml", "--target", "datasets/targets/nav.yaml"],
         3, 1.0, False),
        ("`consistency --trials 40`, a trial", "< 20 ms on 2 cores", ["consistency", "--trials", "40"], 3, 40.0,
         True),
    ]
    if big:
        rows.append(("`calibrate --campaign BIG` (800 MB of text, default flags)", ">= 1 GB/s from text",
                     ["calibrate", "--campaign", big, "--out", out], 3, 1.0, False))
        cache = os.path.join(a.work, "cache")
        rows.append(("`calibrate --campaign BIG --cache_dir C` (cache warm)", "",
                     ["calibrate", "--campaign", big, "--cache_dir", cache, "--out", out], 3, 1.0, False))
    print("before: %s\nafter:  %s\n" % (before, after))
    print("| command | target | before | after |\n|---|---|---|---|")
    for label, target, args, repeats, per, two in rows:
        m = measure([before, after], args, repeats)
        print("| %s | %s | %s | %s |" % (label, target, cell(*m[before], per, two), cell(*m[after], per, two)),
              flush=True)


if __name__ == "__main__":
    main()
