#!/usr/bin/env python3
"""Bakes one mesh with two builds of sketch-bake in turn, `--no-cache --timings` under
/usr/bin/time, and prints each stage's minimum and median for both. This VM's speed moves by up
to 2x between hours, so a before/after figure is only worth the runs that alternate in one go.
Usage: bench-ab.py OLD_SKETCH_BAKE NEW_SKETCH_BAKE MESH [RUNS]  (the outputs are
compared byte for byte, then deleted)."""
import filecmp
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

old, new, mesh = sys.argv[1:4]
runs = int(sys.argv[4]) if len(sys.argv) > 4 else 3
out_dir = tempfile.mkdtemp(prefix="bench-ab-")
builds = {"before": old, "now": new}
stages = {name: {} for name in builds}
# Read the mesh once first, so that the first build's first run does not pay for the disk.
with open(mesh, "rb") as source:
    while source.read(1 << 24):
        pass
for _ in range(runs):
    for name, binary in builds.items():
        output = os.path.join(out_dir, f"{name}.glb")
        command = ["/usr/bin/time", "-f", "TOTAL %e %M", binary, mesh, "-o", output]
        log = subprocess.run(command + ["--no-cache", "--timings"], capture_output=True,
                             text=True, check=True).stderr
        found = stages[name]
        for stage, pattern in [("loading", r"loading .*\(([\d.]+) s"),
                               ("writing", r"writing .*\(([\d.]+) s")]:
            found.setdefault(stage, []).append(float(re.search(pattern, log).group(1)))
        parts = r"(weld|edge graph|curvature|field|flat regions|feature lines) ([\d.]+) s"
        for stage, seconds in re.findall(parts, log):
            found.setdefault(stage, []).append(float(seconds))
        total = re.search(r"TOTAL ([\d.]+) (\d+)", log)
        found.setdefault("whole bake", []).append(float(total.group(1)))
        found.setdefault("peak MiB", []).append(int(total.group(2)) / 1024)
print(f"{mesh}, {runs} runs each, alternating")
order = ["loading", "weld", "edge graph", "curvature", "field", "flat regions", "feature lines",
         "writing", "whole bake", "peak MiB"]
for stage in (s for s in order if s in stages["before"]):
    b, n = stages["before"][stage], stages["now"][stage]
    print(f"{stage:14} before min {min(b):8.2f} median {statistics.median(b):8.2f}"
          f"   now min {min(n):8.2f} median {statistics.median(n):8.2f}")
same = filecmp.cmp(*(os.path.join(out_dir, f"{name}.glb") for name in builds), shallow=False)
print("outputs:", "the same bytes" if same else "DIFFERENT bytes")
shutil.rmtree(out_dir)
