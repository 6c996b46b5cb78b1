#!/usr/bin/env python3
"""The benchmark's table and plot (make -f Makefile.examples benchmark-table).

Reads every run.json of a benchmark folder (named SIZE-ROBOTS-METHOD-SEED.json by Makefile.examples),
groups the runs by cell (world, robots) and method, and prints a Markdown table of the metrics of
DESIGN.md section 5 (mean and spread over the seeds), MMM's exploration time against each baseline's
next to the paper's own ratio (Tables I and II), and the fairness row (one robot). With --plot, writes
an SVG of mean coverage against time, a panel per cell.
"""
import argparse
import glob
import json
import os
import statistics
import sys

METHODS = ["mmm", "burgard", "rooker", "global"]
SIZES = {"small": 2500, "medium": 5500, "large": 10000}
# The paper's exploration times, s (Table I: 10,000 m^2; Table II: 2 robots): (ours, Burgard, Rooker).
PAPER = {("large", 2): (440, 683, 1581), ("large", 3): (397, 492, 1337), ("large", 4): (403, 451, 1107),
         ("small", 2): (118, 139, 128), ("medium", 2): (283, 398, 801)}
COLOURS = {"mmm": "#1f77b4", "burgard": "#ff7f0e", "rooker": "#2ca02c", "global": "#7f7f7f"}


def load(folder):
    cells = {}
    for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
        name = os.path.basename(path)[:-5].split("-")
        if len(name) != 4:
            continue
        world, robots, method, seed = name[0], int(name[1]), name[2], int(name[3])
        try:
            with open(path) as f:
                run = json.load(f)
        except (OSError, ValueError) as e:
            print(f"benchmark-table: {path}: {e}", file=sys.stderr)
            continue
        run["_seed"] = seed  # (from the file name: the ratios pair runs of one seed)
        cells.setdefault((world, robots), {}).setdefault(method, []).append(run)
    return cells


def spread(values, digits=0):
    """mean ± standard deviation (± 0 for one value); '-' for none."""
    if not values:
        return "-"
    m = statistics.mean(values)
    s = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{m:.{digits}f} ± {s:.{digits}f}"


def t99(run):
    v = run["exploration_time"]["99"]
    return v if v is not None else None


def cell_order(key):
    world, robots = key
    return (0 if world in SIZES else 1, list(SIZES).index(world) if world in SIZES else world, robots)


def table(cells):
    out = []
    out.append("| world | robots | method | finished | time to 90% (s) | 95% (s) | 99% (s) | repeated % | re-explored % "
               "| independent % | trajectory (m) | bytes a run | bytes a meeting |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for key in sorted(cells, key=cell_order):
        world, robots = key
        for method in METHODS:
            runs = cells[key].get(method, [])
            if not runs:
                continue
            done = [r for r in runs if r["finished"]]
            times = {c: [r["exploration_time"][c] for r in runs if r["exploration_time"][c] is not None] for c in ("90", "95", "99")}
            out.append("| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
                world + (f" ({SIZES[world]:,} m²)" if world in SIZES else ""), robots, method, len(done), len(runs),
                spread(times["90"]), spread(times["95"]), spread(times["99"]),
                spread([r["repeated_percent"] for r in runs], 1),
                # Runs from binaries before the column existed have no re-explored share.
                spread([r["reexplored_percent"] for r in runs], 1) if all("reexplored_percent" in r for r in runs) else "-",
                spread([r["independent_percent"] for r in runs], 1),
                spread([r["trajectory_length"]["mean"] for r in runs]), spread([r["bytes"]["total"] for r in runs]),
                spread([r["bytes"]["per_meeting"] for r in runs if r["meetings"]])))
    return "\n".join(out)


def ratios(cells):
    out = ["| world | robots | MMM / Burgard | paper | MMM / Rooker | paper | MMM / global | at or below the paper's? |",
           "|---|---|---|---|---|---|---|---|"]
    for key in sorted(cells, key=cell_order):
        world, robots = key
        if robots < 2:
            continue
        c = cells[key]

        def mean99(m, seeds, bound=False):
            """Mean time to 99% over the runs of `seeds`; with `bound`, a run cut before 99% counts its
            time limit (its time is at least that), so that the mean is a lower bound. None when a run
            is missing its time."""
            runs = [r for r in c.get(m, []) if r["_seed"] in seeds]
            v = [t99(r) if t99(r) is not None else (r["options"]["time_limit"] if bound else None) for r in runs]
            return statistics.mean(v) if v and None not in v else None

        def seeds(*methods):
            """The seeds every one of `methods` ran in this cell."""
            return set.intersection(*({r["_seed"] for r in c.get(m, [])} for m in methods))
        row, verdict = [world, str(robots)], []
        paper = PAPER.get(key)
        for k, m in ((1, "burgard"), (2, "rooker")):
            common = seeds("mmm", m)
            ours = mean99("mmm", common)
            theirs, bounded = mean99(m, common), False
            if ours and theirs is None and mean99(m, common, bound=True):
                # Some runs did not finish: their time limits make the mean a lower bound, the ratio an upper one.
                theirs, bounded = mean99(m, common, bound=True), True
            r = ours / theirs if ours and theirs else None
            row.append(("< " if bounded else "") + f"{r:.2f}" if r else "- (unfinished runs)")
            p = paper[0] / paper[k] if paper else None
            row.append(f"{p:.2f}" if p else "-")
            if r and p:
                verdict.append(f"{m} " + ("yes" if r <= p else ("not shown (bound above the paper's)" if bounded else "no")))
        common = seeds("mmm", "global")
        ours, g = mean99("mmm", common), mean99("global", common)
        row.append(f"{ours / g:.2f}" if ours and g else "-")
        row.append(", ".join(verdict) if verdict else "(no paper figure)")
        out.append("| " + " | ".join(row) + " |")
    return "\n".join(out)


def fairness(cells):
    out = ["| world | " + " | ".join(f"{m} 99% (s)" for m in METHODS) + " | largest / smallest |", "|---" * (len(METHODS) + 2) + "|"]
    for key in sorted(cells, key=cell_order):
        world, robots = key
        if robots != 1:
            continue
        means = []
        row = [world]
        for m in METHODS:
            v = [t99(r) for r in cells[key].get(m, []) if t99(r) is not None]
            row.append(spread(v) if v else "-")
            if v:
                means.append(statistics.mean(v))
        row.append(f"{max(means) / min(means):.2f}" if len(means) >= 2 else "-")
        out.append("| " + " | ".join(row) + " |")
    return "\n".join(out)


def plot(cells, path):
    keys = [k for k in sorted(cells, key=cell_order)]
    cols = max(1, min(4, len(keys)))
    rows = (len(keys) + cols - 1) // cols
    W, H, pad = 300, 200, 40
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{cols * (W + pad) + pad}" height="{rows * (H + pad) + 2 * pad}" '
           'font-family="sans-serif" font-size="11">']
    for i, key in enumerate(keys):
        x0, y0 = pad + (i % cols) * (W + pad), pad + (i // cols) * (H + pad)
        tmax = max((r["coverage_over_time"][-1][0] for m in cells[key].values() for r in m if r["coverage_over_time"]), default=1) or 1
        svg.append(f'<rect x="{x0}" y="{y0}" width="{W}" height="{H}" fill="none" stroke="#888"/>')
        svg.append(f'<text x="{x0}" y="{y0 - 6}">{key[0]}, {key[1]} robot{"s" if key[1] > 1 else ""} (0 to {tmax:.0f} s)</text>')
        for m in METHODS:
            runs = cells[key].get(m, [])
            if not runs:
                continue
            # The mean coverage at each sample time (a finished run holds its last value).
            times = sorted({t for r in runs for t, _ in r["coverage_over_time"]})
            pts = []
            for t in times:
                vals = []
                for r in runs:
                    v = [c for s, c in r["coverage_over_time"] if s <= t]
                    vals.append(v[-1] if v else 0)
                pts.append(f"{x0 + W * t / tmax:.1f},{y0 + H * (1 - statistics.mean(vals)):.1f}")
            svg.append(f'<polyline fill="none" stroke="{COLOURS[m]}" stroke-width="1.5" points="{" ".join(pts)}"/>')
    for j, m in enumerate(METHODS):
        svg.append(f'<rect x="{pad + j * 90}" y="{rows * (H + pad) + pad - 10}" width="12" height="12" fill="{COLOURS[m]}"/>'
                   f'<text x="{pad + j * 90 + 16}" y="{rows * (H + pad) + pad}">{m}</text>')
    svg.append("</svg>")
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(svg) + "\n")
    os.replace(path + ".tmp", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--plot", help="write the coverage plot (SVG) here")
    a = ap.parse_args()
    cells = load(a.folder)
    if not cells:
        print(f"benchmark-table: {a.folder}: no runs (SIZE-ROBOTS-METHOD-SEED.json)", file=sys.stderr)
        return 66
    print("## Exploration by cell and method (mean ± standard deviation over the seeds)\n")
    print(table(cells))
    print("\n## MMM's exploration time (99%) against each baseline's, and the paper's ratio\n")
    print(ratios(cells))
    print("\nEach ratio pairs the runs of the seeds both methods ran in that cell (the grid runs five; more")
    print("seeds of some methods in some cells leave the others' out of that ratio).")
    print("\n## Fairness row: one robot, where communication does not matter\n")
    print(fairness(cells))
    if a.plot:
        plot(cells, a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
