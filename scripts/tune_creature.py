#!/usr/bin/env python3
"""Tunes a hand-made creature's weights, biases and box sizes by a local search.

Each round draws 24 perturbations of the best genome so far and keeps the best of them if it
swims farther. A creature's score is the smallest of its distances under each spec given (as
`ero simulate --project SPEC` evaluates it, seed 0), so a second spec with finer integration
(`physics { substeps: 4 }`) keeps the search from rewarding the 60 Hz step's errors
(docs/physics.md, item 3). The structure of the genome is left as it is.

  scripts/tune_creature.py GENOME.json OUT.json --spec SPEC[,SPEC...] [--rounds N] [--seed S]

Prints the best score after each round; OUT.json holds the best genome found.
"""
import argparse
import copy
import json
import math
import os
import random
import subprocess
import sys
import tempfile

ERO = os.environ.get("ERO_BIN", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                         "build", "client", "ero"))
CANDIDATES = 24


def evaluate_under(genomes, spec, workdir):
    files = []
    for i, g in enumerate(genomes):
        path = os.path.join(workdir, f"candidate_{i}.json")
        with open(path, "w") as f:
            json.dump(g, f)
        files.append(path)
    r = subprocess.run([ERO, "simulate", "--project", spec, "--json"] + files,
                       capture_output=True, text=True)
    results = [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]
    if len(results) != len(genomes):
        sys.exit(f"ero simulate failed: {r.stderr.strip()}")
    return [x["fitness"] if x["stop_reason"] == "FINISHED" else 0.0 for x in results]


def evaluate(genomes, specs, workdir):
    return [min(s) for s in zip(*[evaluate_under(genomes, spec, workdir) for spec in specs])]


def perturb(genome, strength, rng):
    g = copy.deepcopy(genome)

    def visit(o):
        if isinstance(o, list):
            for v in o:
                visit(v)
            return
        if not isinstance(o, dict):
            return
        for k, v in list(o.items()):
            if k in ("weight", "bias") and isinstance(v, (int, float)):
                if rng.random() < 0.4:  # weights and biases lie in [-2, 2] (GenomeLimits)
                    o[k] = round(max(-2, min(2, v + rng.gauss(0, 0.2 * strength))), 4)
            elif k == "size" and isinstance(v, dict):
                old = dict(v)
                for axis in "xyz":
                    if rng.random() < 0.3:  # sides at most 1 m
                        v[axis] = round(max(0.02, min(1.0, v[axis] * math.exp(rng.gauss(0, 0.1 * strength)))), 4)
                if v["x"] * v["y"] * v["z"] < 0.0081:  # the smallest box volume, 0.008 m^3
                    v.update(old)
            else:
                visit(v)

    visit(g)
    return g


def save(genome, path):
    with open(path, "w") as f:
        json.dump(genome, f, indent=2)
        f.write("\n")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("genome")
    p.add_argument("out")
    p.add_argument("--spec", required=True, help="comma-separated specs; the score is the minimum")
    p.add_argument("--rounds", type=int, default=30)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    rng = random.Random(a.seed)
    specs = a.spec.split(",")
    with open(a.genome) as f:
        best = json.load(f)
    with tempfile.TemporaryDirectory() as workdir:
        best_score = evaluate([best], specs, workdir)[0]
        print("start", round(best_score, 2), flush=True)
        for r in range(a.rounds):
            strength = 1.0 if r < a.rounds * 0.6 else 0.4  # smaller steps for the last 40 %
            candidates = [perturb(best, strength, rng) for _ in range(CANDIDATES)]
            scores = evaluate(candidates, specs, workdir)
            i = max(range(len(scores)), key=lambda j: scores[j])
            if scores[i] > best_score:
                best, best_score = candidates[i], scores[i]
                save(best, a.out)
            print(r, round(best_score, 2), flush=True)
        save(best, a.out)  # also when no round improved on the start


if __name__ == "__main__":
    main()
