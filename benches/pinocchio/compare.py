#!/usr/bin/env python3
"""Prints kinserve / Pinocchio time ratios from one run of benches/pinocchio/run.sh.

Inputs (in OUT_DIR, default target/pinocchio-bench), for rounds r = 1, 2, ...:
  pinocchio-r<r>.jsonl   lines of bench-inline and bench-lib (bench.cpp) in round r
  criterion-r<r>/        CRITERION_HOME of the kinserve run (cargo bench --bench core) in round r
  machine.txt            optional, lines copied into the report
Writes OUT_DIR/ratios.md and OUT_DIR/ratios.json, and prints the table.

In each round, Pinocchio's time of an operation is the faster of its two builds
(bench-inline: templates compiled with -O3 -march=native; bench-lib: the wheel's
precompiled instances), so every ratio is against the better Pinocchio number.
With several rounds, each side's time is the median over the rounds, and the range of
the per-round ratios is shown.

Standard library only.
"""

import argparse
import glob
import json
import os
import re
import statistics
import sys

# (operation, robot, Pinocchio (robot, op), kinserve criterion id, items per kinserve
#  iteration, target ratio kinserve/Pinocchio, note). For the Panda rows marked in
# NOMIMIC, Pinocchio's time is the faster of its mimic model (nq = 8, as kinserve) and
# the mimic=False model (nq = 9, finger_joint2 independent: the same bodies and work).
ROWS = [
    ("FK (tip pose)", "panda", ("panda", "fk"), "fk/panda", 1, 0.5, ""),
    ("FK (tip pose)", "ur5e", ("ur5e", "fk"), "fk/ur5e", 1, 0.5, ""),
    ("FK + Jacobian", "panda", ("panda", "fk_jacobian"), "fk_jacobian/panda", 1, 0.5, ""),
    ("FK + Jacobian", "ur5e", ("ur5e", "fk_jacobian"), "fk_jacobian/ur5e", 1, 0.5, ""),
    ("gravity", "panda", ("panda", "gravity"), "gravity/panda", 1, 0.5, ""),
    ("gravity", "ur5e", ("ur5e", "gravity"), "gravity/ur5e", 1, 0.5, ""),
    ("frame velocity (tip twist)", "panda", ("panda", "frame_velocity"), "frame_velocity/panda",
     1, 0.5, ""),
    ("frame velocity (tip twist)", "ur5e", ("ur5e", "frame_velocity"), "frame_velocity/ur5e",
     1, 0.5, ""),
    ("Jacobian derivative (tip J̇)", "panda", ("panda", "jacobian_derivative"),
     "jacobian_derivative/panda", 1, 0.5, "kinserve also returns J̇q̇"),
    ("Jacobian derivative (tip J̇)", "ur5e", ("ur5e", "jacobian_derivative"),
     "jacobian_derivative/ur5e", 1, 0.5, "kinserve also returns J̇q̇"),
    ("SVD 6x7 (U, S, V)", "random", ("random", "svd_6x7"), "svd/6x7", 1, 0.5,
     "random entries in [-1, 1)"),
    ("singular values 6x7", "random", ("random", "singular_values_6x7"),
     "singular_values/6x7", 1, 0.5, "random entries in [-1, 1)"),
    ("FK + J + SVD (singularity)", "panda", ("panda", "singularity"), "singularity/panda", 1,
     0.5, "6x8 Jacobian"),
    ("FK + J + SVD (singularity)", "ur5e", ("ur5e", "singularity"), "singularity/ur5e", 1,
     0.5, "6x6 Jacobian"),
    ("batch FK, 1024", "panda", ("panda", "batch_fk_1024"), "batch_fk/panda/1024", 1024,
     0.25, "per configuration"),
    ("batch FK, 16384", "panda", ("panda", "batch_fk_16384"), "batch_fk/panda/16384", 16384,
     0.25, "per configuration"),
    ("batch FK + Jacobian, 1024", "panda", ("panda", "batch_fk_jacobian_1024"),
     "batch_fk_jacobian/panda/1024", 1024, 0.3, "per configuration"),
    ("batch FK + Jacobian, 16384", "panda", ("panda", "batch_fk_jacobian_16384"),
     "batch_fk_jacobian/panda/16384", 16384, 0.3, "per configuration"),
]

# Stricter reference for the Panda rows: Pinocchio on the 7-DOF arm (fingers locked),
# which does less work than kinserve's 8-DOF panda.urdf.
ARM7 = {
    "fk/panda": ("panda_arm7", "fk"),
    "fk_jacobian/panda": ("panda_arm7", "fk_jacobian"),
    "gravity/panda": ("panda_arm7", "gravity"),
    "frame_velocity/panda": ("panda_arm7", "frame_velocity"),
    "jacobian_derivative/panda": ("panda_arm7", "jacobian_derivative"),
    "singularity/panda": ("panda_arm7", "singularity"),
    "batch_fk/panda/1024": ("panda_arm7", "batch_fk_1024"),
    "batch_fk/panda/16384": ("panda_arm7", "batch_fk_16384"),
    "batch_fk_jacobian/panda/1024": ("panda_arm7", "batch_fk_jacobian_1024"),
    "batch_fk_jacobian/panda/16384": ("panda_arm7", "batch_fk_jacobian_16384"),
}

NOMIMIC = {"fk/panda", "fk_jacobian/panda", "gravity/panda", "frame_velocity/panda",
           "jacobian_derivative/panda", "batch_fk/panda/1024",
           "batch_fk/panda/16384", "batch_fk_jacobian/panda/1024",
           "batch_fk_jacobian/panda/16384"}

# Pinocchio timings listed below the table (no kinserve counterpart).
INFO_OPS = re.compile(r"^(fk_jacobian_all_joints|svd_jacobian_.*|frame_velocity_with_placement"
                      r"|jacobian_derivative_all_frames)$")


def load_pinocchio(path):
    """(robot, op) -> {variant: median ns}."""
    out = {}
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("{"):
                r = json.loads(line)
                out.setdefault((r["robot"], r["op"]), {})[r["variant"]] = r["ns"]
    return out


def load_criterion(home):
    """full_id -> median ns per iteration, from every */new/ estimate under home."""
    out = {}
    for dirpath, _dirs, files in os.walk(home):
        if os.path.basename(dirpath) != "new" or "estimates.json" not in files:
            continue
        try:
            with open(os.path.join(dirpath, "benchmark.json")) as f:
                full_id = json.load(f)["full_id"]
            with open(os.path.join(dirpath, "estimates.json")) as f:
                out[full_id] = json.load(f)["median"]["point_estimate"]
        except (OSError, KeyError, ValueError):
            continue
    return out


def busy_warning(machine):
    """A warning when the 1-minute load average before or after the run exceeded half the
    cores: other processes then share the CPU and the wall-clock times are inflated."""
    loads = []
    for l in machine:
        for m in re.finditer(r"load average[^:]*:\s*([0-9.]+)", l):
            loads.append(float(m.group(1)))
    ncpu = os.cpu_count() or 1
    worst = max(loads) if loads else 0.0
    if worst > 0.5 * ncpu:
        return (f"**Warning: the machine was busy (1-minute load average up to {worst:.1f} on "
                f"{ncpu} cores): absolute times are inflated and the ratios are noisy. "
                "Re-run on an idle machine for numbers to rely on.**")
    return ""


def fmt_ns(x):
    if x is None:
        return "—"
    return f"{x:,.1f}" if x < 100 else f"{x:,.0f}"


def fmt_ratio(x):
    return "—" if x is None else f"{x:.3f}"


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out", default=os.path.join(here, "..", "..", "target", "pinocchio-bench"))
    args = ap.parse_args()
    out = os.path.normpath(args.out)

    rounds = []  # [(pinocchio {(robot, op): {variant: ns}}, kinserve {id: ns})]
    for path in sorted(glob.glob(os.path.join(out, "pinocchio-r*.jsonl")),
                       key=lambda p: int(re.search(r"-r(\d+)\.jsonl$", p).group(1))):
        r = re.search(r"-r(\d+)\.jsonl$", path).group(1)
        rounds.append((load_pinocchio(path), load_criterion(os.path.join(out, f"criterion-r{r}"))))
    if not rounds:
        print(f"no {out}/pinocchio-r*.jsonl: run benches/pinocchio/run.sh", file=sys.stderr)
        return 1

    def pin_best(rnd, key):
        v = rnd[0].get(key)
        return min(v.values()) if v else None

    def pin_row(rnd, key, kid):
        """Pinocchio's time for a row in one round, and which model gave it."""
        cands = [(pin_best(rnd, key), key[0])]
        if kid in NOMIMIC:
            cands.append((pin_best(rnd, ("panda_nomimic", key[1])), "panda_nomimic"))
        cands = [c for c in cands if c[0] is not None]
        return min(cands) if cands else (None, None)

    multi = len(rounds) > 1
    header = ("| operation | robot | Pinocchio ns | kinserve ns | kinserve / Pinocchio "
              + ("| per-round ratios " if multi else "")
              + "| target | met | vs Pinocchio 7-DOF arm | notes |")
    sep = "|---|---|---:|---:|---:|" + ("---:|" if multi else "") + "---:|:---:|---:|---|"
    lines = [header, sep]
    records = []
    missing = []
    for op, robot, pkey, kid, items, target, note in ROWS:
        p_pairs = [pin_row(rnd, pkey, kid) for rnd in rounds]
        p_rounds = [p for p, _ in p_pairs]
        models_used = sorted({m for p, m in p_pairs if m})
        k_rounds = [None if kid not in rnd[1] else rnd[1][kid] / items for rnd in rounds]
        a7_rounds = [pin_best(rnd, ARM7[kid]) if kid in ARM7 else None for rnd in rounds]
        p_ns, k_ns, a7 = median(p_rounds), median(k_rounds), median(a7_rounds)
        ratio = None if (p_ns is None or k_ns is None) else k_ns / p_ns
        ratio7 = None if (a7 is None or k_ns is None) else k_ns / a7
        per_round = [k / p for k, p in zip(k_rounds, p_rounds) if k is not None and p]
        met = "—" if ratio is None else ("yes" if ratio <= target else "no")
        if k_ns is None:
            missing.append(kid)
        variants = {}
        keys = [pkey] + ([("panda_nomimic", pkey[1])] if kid in NOMIMIC else [])
        for rnd in rounds:
            for key in keys:
                for v, ns in rnd[0].get(key, {}).items():
                    name = v if key == pkey else f"{v} (mimic=False)"
                    variants.setdefault(name, []).append(ns)
        variants = {v: median(ns) for v, ns in variants.items()}
        vnote = ", ".join(f"{v} {fmt_ns(ns)}" for v, ns in sorted(variants.items()))
        notes = "; ".join(x for x in (note, f"Pinocchio: {vnote}" if vnote else "") if x)
        spread = ""
        if multi:
            spread = ("| " + (f"{min(per_round):.3f}–{max(per_round):.3f} " if per_round else "— "))
        lines.append(
            f"| {op} | {robot} | {fmt_ns(p_ns)} | {fmt_ns(k_ns)} | {fmt_ratio(ratio)} {spread}"
            f"| ≤ {target} | {met} | {fmt_ratio(ratio7)} | {notes} |"
        )
        records.append(
            {
                "operation": op,
                "robot": robot,
                "kinserve_bench": kid,
                "pinocchio_op": f"{pkey[0]}/{pkey[1]}",
                "pinocchio_ns": p_ns,
                "pinocchio_variants_ns": variants,
                "pinocchio_models": models_used,
                "kinserve_ns": k_ns,
                "ratio": ratio,
                "per_round_ratios": per_round,
                "target": target,
                "met": None if ratio is None else ratio <= target,
                "pinocchio_arm7_ns": a7,
                "ratio_vs_arm7": ratio7,
            }
        )

    info = []
    keys = sorted({k for rnd in rounds for k in rnd[0] if INFO_OPS.match(k[1])})
    for key in keys:
        info.append(f"- Pinocchio `{key[0]}/{key[1]}`: "
                    f"{fmt_ns(median(pin_best(rnd, key) for rnd in rounds))} ns")

    machine = []
    mpath = os.path.join(out, "machine.txt")
    if os.path.exists(mpath):
        with open(mpath) as f:
            machine = [l.rstrip("\n") for l in f if l.strip()]

    md = ["# kinserve vs Pinocchio", ""]
    if machine:
        md += [f"- {l}" for l in machine] + [""]
    busy = busy_warning(machine)
    if busy:
        md += [busy, ""]
    md += lines + [""]
    md += ["Times are medians per configuration (per matrix for the SVD rows), single thread"
           + (f", median over {len(rounds)} rounds" if multi else "") + ". "
           "Pinocchio ns is the faster of its two builds (inline / lib) and, for the Panda FK, "
           "FK + Jacobian, gravity, frame velocity, J̇ and batch rows, of its two Panda models "
           "(mimic joint, "
           "nq = 8 as kinserve; mimic=False, nq = 9). "
           "\"vs Pinocchio 7-DOF arm\": kinserve's 8-DOF panda.urdf against Pinocchio on the "
           "arm with the fingers locked (less work for Pinocchio).", ""]
    if info:
        md += ["Pinocchio timings without a kinserve counterpart:"] + info + [""]
    if missing:
        md += ["Missing kinserve benches (no criterion estimate found): "
               + ", ".join(f"`{m}`" for m in missing), ""]
    text = "\n".join(md)
    with open(os.path.join(out, "ratios.md"), "w") as f:
        f.write(text)
    with open(os.path.join(out, "ratios.json"), "w") as f:
        json.dump({"machine": machine, "rounds": len(rounds), "rows": records,
                   "missing": missing}, f, indent=1)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
