#!/usr/bin/env python3
"""fault-table.py DIR: the robustness table (BENCHMARKS.md, "Faults") from the runs of
`make -f Makefile.examples faults` (DIR/SIZE-ROBOTS-FAULT-SEED.json). Per cell, team size and fault: the
runs that reached 95% and 99% coverage, the mean times to 95% and 99%, their cost against the same
seeds without the fault (mean of the per-seed differences), bytes, the packet counts, and whether
every robot's library validated at the end. Markdown on stdout."""
import collections
import glob
import json
import os
import sys

FAULTS = ["none", "loss", "dup", "lost", "late"]
NAMES = {"none": "none", "loss": "30% packet loss", "dup": "30% duplicated, 30% overtaken",
         "lost": "robot 2 lost at 150 s", "late": "robot 2 stuck 100-220 s"}

SIZES = ["small", "medium", "large"]
runs = collections.defaultdict(dict)  # (size, robots, fault) -> seed -> run
for path in glob.glob(os.path.join(sys.argv[1], "*-*-*-*.json")):
    size, robots, fault, seed = os.path.basename(path)[:-5].split("-")
    with open(path) as f:
        runs[(size, int(robots), fault)][int(seed)] = json.load(f)


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def t(run, key):
    return run["exploration_time"][key]


print("| cell | robots | fault | reached 95% | reached 99% | to 95%, s | cost at 95% | to 99%, s | cost at 99% | KB | lost / dup / overtaken / ignored / refused | libraries valid |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for size, robots in sorted({(z, r) for z, r, _ in runs}, key=lambda x: (SIZES.index(x[0]) if x[0] in SIZES else 9, x[1])):
    base = runs.get((size, robots, "none"), {})
    for fault in FAULTS:
        cell = runs.get((size, robots, fault))
        if not cell:
            continue
        seeds = sorted(cell)
        r95 = [s for s in seeds if t(cell[s], "95") is not None]
        r99 = [s for s in seeds if t(cell[s], "99") is not None]
        cost = []
        for key, reached in (("95", r95), ("99", r99)):
            d = [t(cell[s], key) - t(base[s], key) for s in reached if s in base and t(base[s], key) is not None]
            cost.append("-" if fault == "none" else ("%+.0f s" % mean(d) if d else "n/a"))
        b = [cell[s]["bytes"] for s in seeds]
        packets = " / ".join(str(sum(x.get(k, 0) for x in b)) for k in
                             ("packets_lost", "packets_duplicated", "packets_overtaken", "packets_ignored", "packets_refused"))
        valid = sum(all(r["library_valid"] for r in cell[s]["robots"]) for s in seeds)
        print("| %s | %d | %s | %d/%d | %d/%d | %.0f | %s | %.0f | %s | %.0f | %s | %d/%d |" % (
            size, robots, NAMES.get(fault, fault), len(r95), len(seeds), len(r99), len(seeds),
            mean([t(cell[s], "95") for s in r95]), cost[0], mean([t(cell[s], "99") for s in r99]), cost[1],
            mean([x["total"] for x in b]) / 1000, packets, valid, len(seeds)))
