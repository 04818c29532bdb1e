#!/usr/bin/env python3
"""Thread scaling of quirk-merge and quirk-convert: each job with --threads 1
and --threads 2, runs interleaved (1, 2, 1, 2, ...) so that a change of the
machine's speed hits both alike; prints a markdown table of wall and CPU time
(getrusage of the children) and the speed-up against the issue-5 target
(>= 1.8x on 2 cores), by the best and by the median run.

Beside it, the machine's own limit for the same work: two --threads 1 runs
started together, timed in the same rounds as the job. On 2 idle cores they
take as long as one; when they take longer, the machine (not the pipeline) is
the bound. The last column is the speed-up as a share of that limit, round by
round (the median over the rounds): the one-thread time cancels, so it is the
work per second of the two-thread run against that of the two independent
runs, pair time / (2 x two-thread time).

    tools/bench_threads.py [--repeats N] [--workdir DIR] [--bin DIR] [--smoke]

--smoke (run by `tools/bench.sh --quick` in CI): one round of every job on the
small inputs, to check that the script and every job run; no timing is judged.

Inputs: the fixtures (quirk_pairs_m1000.lhe repeated to 2000 events, the jets
file recycled) and the HepMC2/LHE inputs of tools/bench.sh in the workdir
(target/bench/bench.hepmc2, bench.hepmc3, bench.lhe, and bench.hepmc2.gz, the first one
compressed at level 6; jobs whose input is missing are left out with a notice).
"""
import argparse
import os
import resource
import shlex
import statistics
import subprocess
import sys
import time

TARGET = 1.8


def timed(cmds):
    """Run the commands together; wall time of the last to end and CPU of all."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    procs = [
        subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        for c in cmds
    ]
    for c, p in zip(cmds, procs):
        _, err = p.communicate()
        if p.returncode != 0:
            sys.exit(
                f"bench_threads: {shlex.join(c)} failed ({p.returncode}): {err.decode()[-500:]}"
            )
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime
    return wall, cpu


def warm(paths):
    """Read the inputs once, untimed: this VM pages out file pages left unread
    for about a minute (a DAMON pageout scheme), and a run that finds them
    gone pays the disk."""
    for path in paths:
        with open(path, "rb") as f:
            while f.read(1 << 20):
                pass


def repeated_lhe(src, dst, times):
    text = open(src).read()
    a = text.index("<event>")
    b = text.rindex("</event>") + len("</event>\n")
    with open(dst, "w") as f:
        f.write(text[:a] + text[a:b] * times + text[b:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--workdir", default="target/bench")
    ap.add_argument("--bin", default="target/release")
    ap.add_argument(
        "--smoke",
        action="store_true",
        help="CI: one round, quirk-merge on 64 events; checks that every job runs, judges no timing",
    )
    args = ap.parse_args()
    if args.smoke:
        args.repeats = 1
    os.makedirs(args.workdir, exist_ok=True)
    merge = os.path.join(args.bin, "quirk-merge")
    convert = os.path.join(args.bin, "quirk-convert")

    jobs = []
    prod, jets = "fixtures/quirk_pairs_m1000.lhe", "fixtures/scalar_m2000_gg.hepmc2.gz"
    if os.path.exists(prod) and os.path.exists(jets):
        prod2k = os.path.join(args.workdir, "pairs_2000.lhe")
        repeated_lhe(prod, prod2k, 2)
        jobs.append(
            (
                f"quirk-merge {64 if args.smoke else 2000} events (E_frac 1, jets, HepMC2)",
                [merge, prod2k, "--efrac", "1", "--jets", jets, "--recycle-jets", "-q", "-o", "/dev/null"]
                + (["-n", "64"] if args.smoke else []),
                [prod2k, jets],
            )
        )
    else:
        print("NOTICE: fixtures missing: quirk-merge left out", file=sys.stderr)
    for name, src, dst, extra in [
        ("quirk-convert HepMC2 -> HepMC3", "bench.hepmc2", "/dev/null", ["--to", "hepmc3"]),
        ("quirk-convert HepMC3 -> HepMC2", "bench.hepmc3", "/dev/null", ["--to", "hepmc2"]),
        ("quirk-convert LHE -> HepMC2", "bench.lhe", "/dev/null", ["--to", "hepmc2"]),
        ("quirk-convert HepMC2 -> HepMC3.gz", "bench.hepmc2", "par.hepmc3.gz", []),
        # gzip in: the reading thread inflates, the workers parse and format
        ("quirk-convert HepMC2.gz -> HepMC3", "bench.hepmc2.gz", "/dev/null", ["--to", "hepmc3"]),
    ]:
        path = os.path.join(args.workdir, src)
        if not os.path.exists(path):
            print(f"NOTICE: {path} missing (run tools/bench.sh first): {name} left out", file=sys.stderr)
            continue
        out = dst if dst.startswith("/dev/") else os.path.join(args.workdir, dst)
        jobs.append((f"{name} ({os.path.getsize(path) / 1e6:.0f} MB)", [convert, path, out] + extra, [path]))

    print(f"\nThread scaling, {args.repeats} interleaved runs each (wall s, CPU s of all threads):\n")
    print("| job | 1 thread best | median | CPU | 2 threads best | median | CPU | speed-up best | median | two 1-thread runs at once (limit, medians) | CPU of each | speed-up / limit (median of the rounds) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    verdicts = []
    for name, cmd, inputs in jobs:
        warm(inputs)
        runs = {1: [], 2: [], "pair": []}
        one, two = cmd + ["--threads", "1"], cmd + ["--threads", "2"]
        # Each round: one thread, two threads, and the machine's limit (two
        # independent single-thread runs together), in a rotating order. The
        # speed of this VM's two cores changes from minute to minute (they are
        # not always two whole cores of the host), so the limit is measured in
        # the same rounds as the job, not after it.
        steps = [(1, [one]), (2, [two]), ("pair", [one, one])]
        for r in range(args.repeats):
            for key, cmds in steps[r % 3:] + steps[: r % 3]:
                runs[key].append(timed(cmds))
        w1 = [w for w, _ in runs[1]]
        w2 = [w for w, _ in runs[2]]
        wp = [w for w, _ in runs["pair"]]
        c1 = statistics.median(c for _, c in runs[1])
        c2 = statistics.median(c for _, c in runs[2])
        # CPU per run when two run at once: what sharing the machine costs by itself
        cp = statistics.median(c for _, c in runs["pair"]) / 2
        best = min(w1) / min(w2)
        med = statistics.median(w1) / statistics.median(w2)
        # two runs' work in the time of the pair, against one run's work in the median single run
        limit = 2 * statistics.median(w1) / statistics.median(wp)
        # per round: the speed-up (w1 / w2) as a share of what the machine gave in that
        # round (2 w1 / pair): w1 cancels
        share = statistics.median(p / (2 * b) for b, p in zip(w2, wp))
        print(
            f"| {name} | {min(w1):.3f} | {statistics.median(w1):.3f} | {c1:.2f} | {min(w2):.3f} | "
            f"{statistics.median(w2):.3f} | {c2:.2f} | {best:.2f}x | {med:.2f}x | {limit:.2f}x | {cp:.2f} | {100 * share:.0f}% |"
        )
        verdicts.append((name, best, med, limit, share))
    if args.smoke:
        print(f"\nbench_threads --smoke: {len(verdicts)} jobs ran with --threads 1, 2 and two at once (timings not judged)")
        return
    print("\nTargets (issue 5): --threads 2 at least 1.8x faster than --threads 1:")
    for name, best, med, limit, share in verdicts:
        ok = "PASS" if med >= TARGET else "MISS"
        if med < TARGET and limit < TARGET and med >= 0.95 * limit:
            # two independent processes do no better: the cores, not the pipeline
            ok += f" (bound by the machine: two independent 1-thread runs reach {limit:.2f}x here)"
        print(
            f"- {name}: {med:.2f}x by the medians, {best:.2f}x by the best runs (machine limit {limit:.2f}x, "
            f"{100 * share:.0f}% of it per round): {ok}"
        )


if __name__ == "__main__":
    main()
