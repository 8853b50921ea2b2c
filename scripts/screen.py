#!/usr/bin/env python3
"""Screens one reading of the physics: short evolutions on a few seeds, then what bodies they
made and whether their best creatures' distances survive a finer integration (docs/physics.md,
"Screening a reading").

    scripts/screen.py NAME [--set physics.joint_limit=2.5 ...] [--seeds 101,102,103]
                      [--spec examples/thesis/ch4_swimming_fitness.txtpb]
                      [--population 300] [--generations 40] [--out screens]
                      [--table data/screens/screens.csv]

Each seed is `ero run SPEC --seed S` with the settings (`--set BLOCK.FIELD=VALUE`, BLOCK one of
physics, watchdog, validity, learning, check) written into the spec's evaluation. Then the final
generation (individuals.csv) is read for its bodies, the run's best is checked with
`ero simulate --check` (1, 2, 4 and 16 ODE steps per step, `--check-seeds` physics seeds), and
robustness.csv gives the best distance found that the run's own 16-step check kept. One row
per seed is appended to the table (a CSV); `--keep DIR` also copies the run's compact record.
ERO_BIN names another `ero` to run (a copy, so that a build meanwhile changes nothing).

    scripts/screen.py --summary [--table T] [--block screens|confirmation|acceptance]
                      [--write-doc DOC]
    scripts/screen.py --recheck [--table T] [--out screens]

--summary prints the table's readings as Markdown, one line per reading, means over its seeds
(--block acceptance: the creatures' criteria over its runs), or writes it into DOC between
<!-- BLOCK --> and <!-- /BLOCK -->; --recheck analyses every row's run folder again.

The table's columns (fitness in the spec's unit, m for distance; shares 0-1):
  reading, settings, spec, seed, population, generations   what ran
  best_so_far, final_best          the best found in the run, and the last generation's
  best_parts, best_reflection, best_recursion, best_rotor, best_wave_joints, best_max_gap_m
                                   the last generation's best (docs/data.md's measures)
  modal_parts, modal_parts_share, median_parts   the final generation's part counts
  rotors_share, undulating_share, reflecting_share, recursing_share, watchdog_share
                                   shares of the final generation
  top10_undulating                 undulating swimmers among its ten best
  median_gap_m                     the median widest joint gap of its creatures that finished
  checked_generation               the generation whose best was checked (the best found)
  kept_2, kept_4, kept_16          that best's fitness at 2, 4, 16 ODE steps per step, as a share
  seed_cv                          the coefficient of variation of its fitness over the seeds
  robust_fitness                   the smallest of its fitness at 1, 4 and 16 steps
  robust_best                      the best of min(fitness, robust_fitness) in robustness.csv
  minutes                          the run's and its check's wall time
"""
import argparse
import csv
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ERO = os.environ.get("ERO_BIN", os.path.join(ROOT, "build", "client", "ero"))
ROTOR = 2 * 3.141592653589793
BLOCKS = ("physics", "watchdog", "validity", "learning", "check")
# The thesis's Chapter 4 numbers as targets for the robust best: (at least, metres); fitness-based
# search in the barrier is to stay caught under the cup's top at 5 m.
THESIS_TARGETS = {
    "swimming_fitness": (True, 80), "swimming_novelty": (True, 70),
    "barrier_novelty": (True, 10), "barrier_fitness": (False, 5),
}
FIELDS = [
    "reading", "settings", "spec", "seed", "population", "generations",
    "best_so_far", "final_best", "best_parts", "best_reflection", "best_recursion",
    "best_rotor", "best_wave_joints", "best_max_gap_m",
    "modal_parts", "modal_parts_share", "median_parts", "rotors_share", "undulating_share",
    "top10_undulating", "reflecting_share", "recursing_share", "watchdog_share",
    "median_gap_m", "kept_2", "kept_4", "kept_16", "seed_cv", "robust_fitness",
    "checked_generation", "robust_best",
]


def spec_with(spec_path, settings):
    """The spec's text with `settings` ({block: {field: value}}) inside its evaluation."""
    text = open(spec_path).read()
    blocks = "".join(
        "  %s { %s }\n" % (block, " ".join("%s: %s" % kv for kv in fields.items()))
        for block, fields in settings.items())
    if not blocks:
        return text
    if not re.search(r"^evaluation \{", text, re.M):
        return text + "evaluation {\n" + blocks + "}\n"
    return re.sub(r"^evaluation \{\n", "evaluation {\n" + blocks, text, count=1, flags=re.M)


def parse_settings(items):
    settings = {}
    for item in items:
        key, _, value = item.partition("=")
        block, _, field = key.partition(".")
        if block not in BLOCKS or not field or not value:
            sys.exit("error: --set %r: want BLOCK.FIELD=VALUE, BLOCK one of %s" % (item, BLOCKS))
        settings.setdefault(block, {})[field] = value
    return settings


def final_generation(folder):
    with open(os.path.join(folder, "individuals.csv")) as f:
        rows = list(csv.DictReader(f))
    last = max(int(r["generation"]) for r in rows)
    return [r for r in rows if int(r["generation"]) == last], last


def analyse(folder, check_seeds, threads):
    rows, last = final_generation(folder)
    n = len(rows)
    parts = [int(r["parts"]) for r in rows]
    counts = {}
    for p in parts:
        counts[p] = counts.get(p, 0) + 1
    modal = max(counts, key=lambda p: (counts[p], -p))
    by_fitness = sorted(rows, key=lambda r: -float(r["fitness"]))
    best = by_fitness[0]
    finished = [r for r in rows if r["stop_reason"] == "finished"]
    with open(os.path.join(folder, "generations.csv")) as f:
        generations = list(csv.DictReader(f))
    out = {
        "best_so_far": float(generations[-1]["best_so_far"]),
        "final_best": float(best["fitness"]),
        "best_parts": int(best["parts"]),
        "best_reflection": int(best["reflection"]),
        "best_recursion": int(best["recursion"]),
        "best_rotor": int(float(best["max_turn_rad"]) > ROTOR),
        "best_wave_joints": int(best["wave_joints"]),
        "best_max_gap_m": float(best["max_gap_m"]),
        "modal_parts": modal,
        "modal_parts_share": counts[modal] / n,
        "median_parts": statistics.median(parts),
        "rotors_share": sum(float(r["max_turn_rad"]) > ROTOR for r in rows) / n,
        "undulating_share": sum(int(r["wave_joints"]) >= 2 for r in rows) / n,
        "top10_undulating": sum(int(r["wave_joints"]) >= 2 for r in by_fitness[:10]),
        "reflecting_share": sum(int(r["reflection"]) for r in rows) / n,
        "recursing_share": sum(int(r["recursion"]) for r in rows) / n,
        "watchdog_share": sum(r["stop_reason"] not in ("finished", "invalid") for r in rows) / n,
        "median_gap_m": statistics.median(float(r["max_gap_m"]) for r in finished) if finished else 0,
    }
    # The best found in the run (the first generation whose best reached the best so far),
    # checked from the results folder.
    checked = next(int(g["generation"]) for g in generations
                   if float(g["best_fitness"]) >= out["best_so_far"])
    out["checked_generation"] = checked
    best_file = os.path.join(folder, "best", "gen_%04d.json" % checked)
    check = subprocess.run(
        [ERO, "simulate", best_file, "--project", folder, "--check", "--check-substeps",
         "1,2,4,16", "--check-seeds", str(check_seeds), "--threads", str(threads), "--json"],
        capture_output=True, text=True)
    if check.returncode != 0:
        sys.exit("error: ero simulate --check: %s" % check.stderr.strip())
    result = json.loads(check.stdout.splitlines()[-1])
    rows_by_k = {r["substeps"]: r for r in result["rows"]}
    for k in (2, 4, 16):
        # (null: a best of no fitness that moves at the finer step; nothing of it is lost)
        kept = rows_by_k[k]["kept"]
        out["kept_%d" % k] = 1.0 if kept is None else min(kept, 10.0)
    out["seed_cv"] = rows_by_k[1]["cv"]
    out["robust_fitness"] = min(result["fitness"], rows_by_k[4]["fitness"][0],
                                rows_by_k[16]["fitness"][0])
    # The run's own check of every generation's best (robustness.csv): the best distance found
    # that the 16-step test keeps.
    out["robust_best"] = 0.0
    robustness = os.path.join(folder, "robustness.csv")
    if os.path.exists(robustness):
        with open(robustness) as f:
            for r in csv.DictReader(f):
                if r["robust_fitness"]:
                    out["robust_best"] = max(out["robust_best"],
                                             min(float(r["fitness"]), float(r["robust_fitness"])))
    return out


def recheck(table, out, check_seeds, threads):
    """Every row analysed again from its run folder under `out`."""
    with open(table) as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        folder = os.path.join(out, row["reading"], "seed_%s" % row["seed"])
        if not os.path.exists(os.path.join(folder, "individuals.csv")):
            sys.exit("error: %s: no run folder to check again" % folder)
        row.update({k: (round(v, 6) if isinstance(v, float) else v)
                    for k, v in analyse(folder, check_seeds, threads).items()})
        print("%s seed %s: kept %.0f/%.0f %% at 4/16" % (row["reading"], row["seed"],
              100 * float(row["kept_4"]), 100 * float(row["kept_16"])), flush=True)
    fields = FIELDS + ["minutes"]
    with open(table + ".tmp", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(table + ".tmp", table)


def keep(folder, record, row):
    """A run's compact record: what its row rests on, a few tens of kB."""
    os.makedirs(record, exist_ok=True)
    for name in ("spec.txtpb", "generations.csv", "robustness.csv"):
        if os.path.exists(os.path.join(folder, name)):
            shutil.copy(os.path.join(folder, name), os.path.join(record, name))
    rows, last = final_generation(folder)
    with open(os.path.join(folder, "individuals.csv")) as f:
        fields = csv.DictReader(f).fieldnames
    with open(os.path.join(record, "final_generation.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    best = "gen_%04d.json" % row["checked_generation"]
    shutil.copy(os.path.join(folder, "best", best), os.path.join(record, "best_" + best))


def append(table, row):
    """Appends `row` to the table, rewriting it first when its columns are older ones."""
    fields = FIELDS + ["minutes"]
    if os.path.exists(table):
        with open(table) as f:
            reader = csv.DictReader(f)
            if reader.fieldnames != fields:
                rows = list(reader)
                with open(table + ".tmp", "w", newline="") as out:
                    writer = csv.DictWriter(out, fieldnames=fields, extrasaction="ignore")
                    writer.writeheader()
                    writer.writerows(rows)
                os.replace(table + ".tmp", table)
    fresh = not os.path.exists(table)
    with open(table, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        if fresh:
            writer.writeheader()
        writer.writerow(row)


def summary(table, doc=None, block="screens"):
    """Prints the table as Markdown, or writes it into `doc` between <!-- BLOCK --> and
    <!-- /BLOCK -->."""
    lines = []
    emit = lines.append
    (_acceptance if block == "acceptance" else _summary)(table, emit)
    if not doc:
        print("\n".join(lines))
        return
    text = open(doc).read()
    start, end = "<!-- %s -->\n" % block, "<!-- /%s -->" % block
    if start not in text or end not in text:
        sys.exit("error: %s has no %s ... %s block" % (doc, start.strip(), end))
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    with open(doc, "w") as f:
        f.write(head + start + "\n".join(lines) + "\n" + end + tail)


def _acceptance(table, emit):
    """The thesis's creatures as criteria, measured over the table's runs (each reading an arm)."""
    with open(table) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return
    num = lambda r, k: float(r[k])
    n = len(rows)
    share = lambda pred, rs: "%d of %d" % (sum(1 for r in rs if pred(r)), len(rs))
    emit("| criterion | target | measured | met |")
    emit("|---|---|---|---|")
    arms = sorted(set(r["reading"] for r in rows))
    counts = [sum(1 for r in rows if r["reading"] == arm) for arm in arms]
    emit("| fresh seeds per arm | ≥ 3 | %s | %s |" % (
        ", ".join("%s %d" % (arm, c) for arm, c in zip(arms, counts)),
        "yes" if min(counts) >= 3 and len(arms) >= 4 else "no"))
    parts = statistics.median(num(r, "best_parts") for r in rows)
    emit("| final bests' median parts | ≥ 4 | %g (%s) | %s |" % (
        parts, ", ".join(r["best_parts"] for r in rows), "yes" if parts >= 4 else "no"))
    refl = sum(1 for r in rows if r["best_reflection"] == "1" or r["best_recursion"] == "1")
    emit("| bests using reflection or recursion | ≥ 30 %% | %s | %s |" % (
        share(lambda r: r["best_reflection"] == "1" or r["best_recursion"] == "1", rows),
        "yes" if refl >= 0.3 * n else "no"))
    rot = sum(1 for r in rows if r["best_rotor"] == "1")
    emit("| bests that are rotors | ≤ 50 %% | %s | %s |" % (
        share(lambda r: r["best_rotor"] == "1", rows), "yes" if rot <= 0.5 * n else "no"))
    und = sum(1 for r in rows if int(r["top10_undulating"]) > 0)
    emit("| runs with an undulating swimmer among the ten best | ≥ 25 %% | %s | %s |" % (
        share(lambda r: int(r["top10_undulating"]) > 0, rows), "yes" if und >= 0.25 * n else "no"))
    mono = max(num(r, "modal_parts_share") for r in rows)
    emit("| the commonest part count's share of a final population | ≤ 80 %% | at most %.0f %% | %s |" % (
        100 * mono, "yes" if mono <= 0.8 else "no"))
    for arm in sorted(set(r["reading"] for r in rows)):
        rs = [r for r in rows if r["reading"] == arm]
        kept = sum(1 for r in rs if num(r, "kept_4") >= 0.9 and num(r, "kept_16") >= 0.9)
        emit("| %s: bests keeping ≥ 90 %% at 4 and 16 steps | ≥ 90 %% | %s | %s |" % (
            arm, share(lambda r: num(r, "kept_4") >= 0.9 and num(r, "kept_16") >= 0.9, rs),
            "yes" if kept >= 0.9 * len(rs) else "no"))
        cv = max(num(r, "seed_cv") for r in rs)
        emit("| %s: CV over 10 physics seeds | ≤ 10 %% | %s | %s |" % (
            arm, ", ".join("%.0f %%" % (100 * num(r, "seed_cv")) for r in rs),
            "yes" if cv <= 0.1 else "no"))
        gap = statistics.median(num(r, "median_gap_m") for r in rs)
        emit("| %s: the median creature's widest joint gap | ≤ 0.01 m | %.3f m | %s |" % (
            arm, gap, "yes" if gap <= 0.01 else "no"))
        robust = statistics.mean(num(r, "robust_best") for r in rs)
        at_least, target = THESIS_TARGETS.get(arm, (None, None))
        emit("| %s: robust best (16 steps), mean | %s | %.1f m (%s) | %s |" % (
            arm, "≥ %g m" % target if at_least else "≤ %g m (trapped)" % target if target else "–",
            robust, ", ".join("%.1f" % num(r, "robust_best") for r in rs),
            "–" if target is None else
            "yes" if (robust >= target if at_least else robust <= target) else "no"))


def _summary(table, emit):
    with open(table) as f:
        rows = list(csv.DictReader(f))
    readings = []
    for r in rows:
        key = (r["reading"], r["spec"], r["population"], r["generations"])
        if key not in readings:
            readings.append(key)
    emit("| reading | settings | size | seeds | best so far (m) | robust (m) | best's parts "
         "| modal parts (share) | rotors | undulating (top 10) | refl. / rec. | kept at 4 / 16 "
         "| seed CV | median gap (m) | min / seed |")
    emit("|" + "---|" * 15)
    for key in readings:
        rs = [r for r in rows if (r["reading"], r["spec"], r["population"], r["generations"]) == key]
        mean = lambda f: statistics.mean(float(r[f]) for r in rs)
        emit("| %s | %s | %s × %s | %d | %.1f (%s) | %.1f | %s | %s | %.0f %% | %.0f %% (%s) "
              "| %.0f / %.0f %% | %.0f / %.0f %% | %.1f %% | %.3f | %.1f |" % (
                  key[0], rs[0]["settings"] or "defaults", key[2], key[3], len(rs),
                  mean("best_so_far"), ", ".join("%.1f" % float(r["best_so_far"]) for r in rs),
                  mean("robust_fitness"), ", ".join(r["best_parts"] for r in rs),
                  ", ".join("%s (%.0f %%)" % (r["modal_parts"], 100 * float(r["modal_parts_share"]))
                            for r in rs),
                  100 * mean("rotors_share"), 100 * mean("undulating_share"),
                  ", ".join(r["top10_undulating"] for r in rs),
                  100 * mean("reflecting_share"), 100 * mean("recursing_share"),
                  100 * mean("kept_4"), 100 * mean("kept_16"), 100 * mean("seed_cv"),
                  mean("median_gap_m"), mean("minutes")))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("name", nargs="?")
    ap.add_argument("--set", action="append", default=[], metavar="BLOCK.FIELD=VALUE")
    ap.add_argument("--seeds", default="101,102,103")
    ap.add_argument("--spec", default="examples/thesis/ch4_swimming_fitness.txtpb")
    ap.add_argument("--population", type=int, default=300)
    ap.add_argument("--generations", type=int, default=40)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--check-seeds", type=int, default=5)
    ap.add_argument("--out", default="screens")
    ap.add_argument("--table", default="data/screens/screens.csv")
    ap.add_argument("--keep", metavar="DIR",
                    help="copy each run's compact record to DIR/NAME/seed_S (spec, generations, "
                         "robustness, the final generation's rows, the checked best)")
    ap.add_argument("--recheck", action="store_true",
                    help="analyse every row's run folder again (the check as the current ero makes it)")
    ap.add_argument("--summary", action="store_true", help="print the table as Markdown")
    ap.add_argument("--write-doc", metavar="DOC",
                    help="with --summary: write the table into DOC's <!-- BLOCK --> block")
    ap.add_argument("--block", default="screens", help="the block --write-doc replaces")
    args = ap.parse_args()
    os.chdir(ROOT)
    if args.summary:
        summary(args.table, args.write_doc, args.block)
        return
    if args.recheck:
        recheck(args.table, args.out, args.check_seeds, args.threads)
        return
    if not args.name or not re.fullmatch(r"[A-Za-z0-9_.+-]+", args.name):
        sys.exit("error: a reading's NAME (letters, digits, _ . + -) is needed")
    settings = parse_settings(args.set)
    os.makedirs(os.path.join(args.out, args.name), exist_ok=True)
    spec = os.path.join(args.out, args.name, "spec.txtpb")
    with open(spec, "w") as f:
        f.write(spec_with(args.spec, settings))
    os.makedirs(os.path.dirname(args.table) or ".", exist_ok=True)
    for seed in [int(s) for s in args.seeds.split(",")]:
        folder = os.path.join(args.out, args.name, "seed_%d" % seed)
        start = time.time()
        run = subprocess.run(
            [ERO, "run", spec, "--seed", str(seed), "--population", str(args.population),
             "--generations", str(args.generations), "--threads", str(args.threads), "--out",
             folder, "--overwrite", "--quiet"], capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit("error: ero run (seed %d): %s" % (seed, run.stderr.strip()))
        minutes = (time.time() - start) / 60
        row = analyse(folder, args.check_seeds, args.threads)
        row.update(reading=args.name, settings=" ".join(args.set), spec=args.spec, seed=seed,
                   population=args.population, generations=args.generations)
        row["minutes"] = round(minutes, 2)
        if args.keep:
            keep(folder, os.path.join(args.keep, args.name, "seed_%d" % seed), row)
        append(args.table, {k: (round(v, 6) if isinstance(v, float) else v) for k, v in row.items()})
        print("%s seed %d: best %.1f m (%d parts), modal %d parts (%.0f %%), rotors %.0f %%, "
              "undulating %.0f %%, kept %.0f/%.0f %% at 4/16, %.1f min" % (
                  args.name, seed, row["best_so_far"], row["best_parts"], row["modal_parts"],
                  100 * row["modal_parts_share"], 100 * row["rotors_share"],
                  100 * row["undulating_share"], 100 * row["kept_4"], 100 * row["kept_16"],
                  minutes), flush=True)


if __name__ == "__main__":
    main()
