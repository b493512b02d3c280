"""Helpers the benchmark scripts share: the machine line, load averages, medians, growth exponents.

The benchmarks run on a 2-core machine that other work shares, so every
table names the machine and the load average when it was measured.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo ("unknown CPU" elsewhere)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def load() -> float:
    """The 1-minute load average (nan where the system has none)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def loads() -> str:
    """The 1, 5 and 15-minute load averages, as ``0.8 / 0.5 / 0.3``."""
    if not hasattr(os, "getloadavg"):
        return "n/a"
    return " / ".join(f"{x:.1f}" for x in os.getloadavg())


def machine() -> str:
    """One line: cores, CPU, Python, numpy, load averages and the date."""
    import numpy

    when = time.strftime("%Y-%m-%d %H:%M %Z")
    return (
        f"{os.cpu_count()} cores (nproc), {cpu_model()}, Python {platform.python_version()}, "
        f"numpy {numpy.__version__}, load average {loads()} (1/5/15 min) at start, {when}"
    )


def revision() -> str:
    """The commit the package runs from, and the fabkit files changed in the work tree (others' work in progress)."""
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, encoding="utf-8", errors="replace", timeout=10).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "fabkit"], cwd=root, capture_output=True, encoding="utf-8", errors="replace", timeout=10
        ).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return "unknown revision"
    changed = sorted(line[3:] for line in dirty if line.strip())
    return f"commit {head or '?'}" + (f", uncommitted changes in {', '.join(changed)}" if changed else ", clean")


def median_time(fn, repeat: int) -> tuple[float, list[float], object]:
    """Run ``fn()`` ``repeat`` times; return the median wall seconds, all times, and the last result."""
    times = []
    out = None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, out


def growth(n1: float, t1: float, n2: float, t2: float) -> float:
    """The exponent p in t ~ n^p between two sizes: log(t2/t1) / log(n2/n1)."""
    if min(n1, n2, t1, t2) <= 0 or n1 == n2:
        return float("nan")
    return math.log(t2 / t1) / math.log(n2 / n1)


def nlogn_growth(n1: float, n2: float) -> float:
    """The exponent that n log n itself shows between two sizes (a little above 1)."""
    return growth(n1, n1 * math.log(n1), n2, n2 * math.log(n2))
