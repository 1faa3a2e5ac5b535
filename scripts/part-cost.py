#!/usr/bin/env python3
"""The cost of splitting a render into parts, measured.

    python3 scripts/part-cost.py [--snell BIN] [--parts 1,2,4,8,16] [--size 1024]
                                 [--spp 16] [--threads 0] SCENE

Renders SCENE once whole and then as N parts (`snell render --part K/N`, each part its
own process, one after another, as N tasks of a job array would on N machines) for
every N given, and reports per N:

  * the sum of the parts' times against the single render (the overhead of splitting:
    every part loads the scene and builds its accelerator again),
  * the parts' time outside the render (start, load, build, write), summed,
  * the slowest part against the mean (the balance: 1.0 is perfect), in time and in
    rays traced (which no other load on the machine disturbs),

and checks that the merged parts are the single render's file byte for byte. Times are
the CPU seconds (user + system) of each process, which another load on a shared
machine disturbs far less than wall-clock time; the time outside the render is wall
clock. The report is markdown, on standard output.
"""

import argparse
import filecmp
import os
import re
import resource
import subprocess
import sys
import tempfile
import time


def cpu_of_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(cmd):
    """(CPU seconds, wall seconds, wall seconds outside the render) of one snell run."""
    start, cpu = time.perf_counter(), cpu_of_children()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    seconds = time.perf_counter() - start
    build = re.search(r"time: build ([0-9.]+) s, render ([0-9.]+) s", out)
    rays = re.search(r"\(([0-9.]+)([kMG]?) total", out)
    scale = {"": 1, "k": 1e3, "M": 1e6, "G": 1e9}
    traced = float(rays.group(1)) * scale[rays.group(2)] if rays else 0.0
    # Everything but the render itself: start, load, build, write.
    outside = seconds - (float(build.group(2)) if build else 0.0)
    return cpu_of_children() - cpu, seconds, outside, traced


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene")
    p.add_argument("--snell", default="target/release/snell")
    p.add_argument("--parts", default="1,2,4,8,16")
    p.add_argument("--size", type=int, default=1024)
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--threads", type=int, default=0)
    a = p.parse_args()
    counts = [int(n) for n in a.parts.split(",")]
    settings = ["--width", str(a.size), "--height", str(a.size), "--spp", str(a.spp), "--threads", str(a.threads)]
    with tempfile.TemporaryDirectory() as d:
        single_path = os.path.join(d, "single.exr")
        load_start = time.perf_counter()
        single, wall, outside, _ = run([a.snell, "render", a.scene, *settings, "-o", single_path])
        print(f"# Cost of splitting {a.scene}, {a.size}×{a.size}, {a.spp} spp\n")
        print(f"single render: {single:.2f} CPU s, {wall:.2f} s wall ({outside:.2f} s outside the render)\n")
        print("| parts | sum of parts, CPU s | sum / single | outside the render, summed, s | slowest / mean | most rays / mean | merged = single |")
        print("|--:|--:|--:|--:|--:|--:|:-:|")
        sys.stdout.flush()
        for n in counts:
            times, builds, rays, files = [], [], [], []
            for k in range(n):
                path = os.path.join(d, f"n{n}-p{k}.exr")
                t, _, b, r = run([a.snell, "render", a.scene, *settings, "--part", f"{k}/{n}", "-o", path])
                times.append(t)
                builds.append(b)
                rays.append(r)
                files.append(path)
            merged = os.path.join(d, f"n{n}.exr")
            subprocess.run([a.snell, "merge", *files, "-o", merged], check=True, capture_output=True)
            same = filecmp.cmp(merged, single_path, shallow=False)
            total, mean = sum(times), sum(times) / n
            print(
                f"| {n} | {total:.2f} | {total / single:.3f} | {sum(builds):.2f} | {max(times) / mean:.3f} |"
                f" {max(rays) / (sum(rays) / n):.3f} |"
                f" {'yes' if same else 'NO'} |"
            )
            sys.stdout.flush()
            if not same:
                sys.exit(f"part-cost: {n} parts merged differ from the single render")
        print(f"\n({time.perf_counter() - load_start:.0f} s in all)")


if __name__ == "__main__":
    main()
