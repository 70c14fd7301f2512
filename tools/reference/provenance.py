#!/usr/bin/env python3
"""Check that the committed Pinocchio fixtures are what pinocchio_fixtures.py writes today.

Usage (from anywhere; run with the venv of tools/reference/requirements.txt):
  python tools/reference/provenance.py [--fixtures tests/fixtures/pinocchio] [--keep DIR]

Regenerates the fixtures of every robots/*.urdf with the command of tools/reference/README.md,
run from the repo root (so each fixture's "urdf" field is "robots/<name>.urdf"):

  python tools/reference/pinocchio_fixtures.py --urdf robots/a.urdf --urdf robots/b.urdf ... --out TMP

and compares TMP with the committed directory BYTE FOR BYTE (file set and contents). With the
versions pinned in requirements.txt the output is deterministic (seeded samples, repr() floats),
so any difference means the committed fixtures are not reproducible: a fixture edited by hand,
a URDF changed without regenerating its fixture, a robot without a fixture, or a generator change.
For every differing file it prints a summary: the number of differing lines, the first few,
and the largest numeric difference (after parsing both as JSON) with where it is.
Exit status 0 when everything is identical.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Iterator, List, Optional, Tuple

ROOT = Path(__file__).resolve().parents[2]
SHOWN_LINES = 6


def numbers(a, b, where: str = "") -> Iterator[Tuple[float, str]]:
    """(|a - b|, where) for every pair of numbers at the same place; inf where the structure differs."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            yield math.inf, f"{where or '/'}: keys differ ({sorted(a.keys() ^ b.keys())[:4]})"
        for k in a.keys() & b.keys():
            yield from numbers(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield math.inf, f"{where}: lengths {len(a)} vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            yield from numbers(x, y, f"{where}[{i}]")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        yield abs(float(a) - float(b)), where
    elif a != b:
        yield math.inf, f"{where}: {json.dumps(a)[:60]} vs {json.dumps(b)[:60]}"


def summarize(committed: Path, regenerated: Path) -> List[str]:
    old = committed.read_text().splitlines()
    new = regenerated.read_text().splitlines()
    diff = [d for d in difflib.unified_diff(old, new, "committed", "regenerated", n=0, lineterm="")
            if not d.startswith(("---", "+++"))]
    changed = sum(1 for d in diff if d[:1] in "+-")
    out = [f"{changed} line(s) differ (committed {len(old)} lines, regenerated {len(new)})"]
    out += [f"    {d[:160]}" for d in diff[:SHOWN_LINES]]
    if len(diff) > SHOWN_LINES:
        out.append(f"    ... ({len(diff) - SHOWN_LINES} more diff lines)")
    try:
        worst = max(numbers(json.loads(committed.read_text()), json.loads(regenerated.read_text())),
                    default=(0.0, ""))
        if worst[0] == 0.0:
            out.append("parsed as JSON, every number is the same double: only the text differs")
        else:
            out.append(f"largest numeric difference {worst[0]:.3g} at {worst[1] or '-'}")
    except json.JSONDecodeError as e:
        out.append(f"not comparable as JSON: {e}")
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fixtures", default="tests/fixtures/pinocchio", help="committed fixtures (repo-relative)")
    ap.add_argument("--keep", help="write the regenerated fixtures here (default: a temporary directory)")
    args = ap.parse_args(argv)

    committed_dir = ROOT / args.fixtures
    urdfs = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "robots").glob("*.urdf"))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.keep).resolve() if args.keep else Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        cmd = [sys.executable, "tools/reference/pinocchio_fixtures.py"]
        for u in urdfs:
            cmd += ["--urdf", u]
        cmd += ["--out", str(out)]
        print("+ (cd " + str(ROOT) + " && " + " ".join(cmd[1:]) + ")", flush=True)
        gen = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if gen.returncode != 0:
            print(gen.stdout)
            print(f"provenance: FAILED: pinocchio_fixtures.py exited with status {gen.returncode}")
            return 1
        print(gen.stdout.strip().splitlines()[-1])

        committed = {p.name for p in committed_dir.glob("*.json")}
        regenerated = {p.name for p in out.glob("*.json")}
        problems = 0
        for name in sorted(committed | regenerated):
            c, r = committed_dir / name, out / name
            if name not in regenerated:
                print(f"DIFF {name}: committed, but no robots/*.urdf regenerates it (stale fixture?)")
            elif name not in committed:
                print(f"DIFF {name}: regenerated from robots/{Path(name).stem}.urdf, but not committed "
                      f"in {args.fixtures}")
            elif c.read_bytes() != r.read_bytes():
                print(f"DIFF {name}: " + "\n     ".join(summarize(c, r)))
            else:
                print(f"same {name} ({c.stat().st_size} bytes)")
                continue
            problems += 1
    if problems:
        print(f"provenance: FAILED: {problems} of {len(committed | regenerated)} fixture(s) differ from a fresh "
              f"regeneration. If the change is deliberate (a URDF or the generator changed), regenerate with\n"
              f"  python tools/reference/pinocchio_fixtures.py $(for f in robots/*.urdf; do echo --urdf \"$f\"; done)"
              f" --out {args.fixtures}\nand commit the fixtures with the change.")
        return 1
    print(f"provenance: all {len(committed)} committed fixtures regenerate byte for byte")
    return 0


if __name__ == "__main__":
    sys.exit(main())
