#!/usr/bin/python3
"""Markdown table of a zenith_bench JSON file (Google Benchmark, run with repetitions and
aggregates): per benchmark the median CPU and wall time over the repetitions, their spread
(coefficient of variation of the CPU time), the target where the benchmark states one (its
target_us counter) and whether the median CPU time meets it.

usage: bench_table.py BENCH_JSON MACHINE_TXT > table.md
"""
import json
import sys

UNIT_TO_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}


def fmt_us(us):
    if us < 1.0:
        return f"{us * 1e3:.1f} ns"
    if us < 1000.0:
        return f"{us:.3g} µs" if us < 100 else f"{us:.0f} µs"
    return f"{us / 1e3:.3g} ms"


def main():
    bench = json.load(open(sys.argv[1]))
    machine = open(sys.argv[2]).read().strip().splitlines()
    rows = {}
    order = []
    for b in bench["benchmarks"]:
        if b.get("run_type") != "aggregate":
            continue
        name = b["run_name"]
        if name not in rows:
            rows[name] = {}
            order.append(name)
        scale = UNIT_TO_US[b.get("time_unit", "ns")]
        agg = b["aggregate_name"]
        if agg == "cv":
            rows[name]["cv"] = b["cpu_time"]
        else:
            rows[name][agg] = (b["cpu_time"] * scale, b["real_time"] * scale)
        if agg == "median":
            rows[name]["target_us"] = b.get("target_us")
            rows[name]["repetitions"] = b.get("repetitions")
    ctx = bench["context"]
    print("| benchmark | median CPU | median wall | CPU CV | target | met (CPU) |")
    print("|---|---:|---:|---:|---:|:---:|")
    missed = []
    for name in order:
        r = rows[name]
        if "median" not in r:
            continue
        cpu, wall = r["median"]
        target = r.get("target_us")
        met = ""
        if target:
            met = "yes" if cpu <= target else "**no**"
            if cpu > target:
                missed.append(name)
        cv = f"{100 * r['cv']:.0f} %" if "cv" in r else ""
        cpu_text = fmt_us(cpu)
        if name.endswith("/manual_time"):
            # Timed by hand around the measured call; CPU time counts the untimed set-up too.
            cpu_text, cv = "(set-up incl.)", ""
        print(f"| {name} | {cpu_text} | {fmt_us(wall)} | {cv} | "
              f"{'≤ ' + fmt_us(target) if target else ''} | {met} |")
    reps = next((r.get("repetitions") for r in rows.values() if r.get("repetitions")), "?")
    print()
    version = ctx.get("library_version")
    print(f"Medians over {reps} repetitions (Google Benchmark{' ' + version if version else ''}; "
          f"it reports its own library as a {ctx.get('library_build_type', '?')} build, the "
          "measured code is the host-release preset, -O3). Wall time counts the other processes "
          "of a shared machine; CPU time is the process's own, so targets are judged on it.")
    if missed:
        print(f"Targets missed: {', '.join(missed)}.")
    print()
    for line in machine:
        print(f"- {line}")
    print(f"- load average at the end: {' '.join(open('/proc/loadavg').read().split()[:3])}")


if __name__ == "__main__":
    main()
