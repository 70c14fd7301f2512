#!/usr/bin/env python3
"""kinserve's SRDF named states against Pinocchio's, on the SRDFs of example-robot-data.

Every `*.srdf` of the example-robot-data package is paired with the URDFs of the same package whose
`<robot name>` is the SRDF's. Each pair is uploaded to a release kinserve (started here on free ports, like
rtb_conformance.py) with `{"urdf": …, "srdf": …}`; a pair refused because the SRDF names joints or links the
URDF lacks is uploaded again with `"srdf_lenient": true` (those elements skipped, as Pinocchio skips them);
pairs kinserve still refuses (a floating or planar joint, …) are listed as skipped with kinserve's message. For the others,
Pinocchio builds the same URDF (fixed base, as kinserve does) and `pin.loadReferenceConfigurations` reads
the SRDF; for every group_state kinserve lists, each joint value the SRDF gives must be Pinocchio's
reference configuration's (a continuous joint's angle from its cos/sin pair) to --tol. Joints a state does
not give are not compared: Pinocchio takes its neutral configuration there, kinserve the middle of the
limits (docs/conventions.md, SRDF). Then FK with `"q": "<state>"` must be FK of the state's q, bit for bit.

One line per pair; exit 1 on a disagreement, 2 when the server cannot be started.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rtb_conformance import ROOT, ServerFailed, call, kinserve_server  # noqa: E402


def erd_files(ext: str) -> List[Path]:
    from importlib import metadata
    dist = metadata.distribution("example-robot-data")
    files = [Path(dist.locate_file(f)).resolve() for f in (dist.files or []) if str(f).endswith(ext)]
    return sorted(f for f in files if "/robots/" in f.as_posix() and f.is_file())


def robot_name(path: Path) -> Optional[str]:
    try:
        return ET.parse(path).getroot().attrib.get("name")
    except ET.ParseError:
        return None


def package(path: Path) -> Path:
    """The robot package directory (…/robots/<pkg>)."""
    parts = path.parts
    i = parts.index("robots")
    return Path(*parts[: i + 2])


def pairs() -> List[Tuple[Path, Path]]:
    urdfs = erd_files(".urdf")
    out = []
    for s in erd_files(".srdf"):
        name = robot_name(s)
        for u in urdfs:
            if package(u) == package(s) and robot_name(u) == name:
                out.append((u, s))
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--server", default=os.environ.get("KINSERVE_BIN") or "target/release/kinserve")
    ap.add_argument("--tol", type=float, default=1e-12)
    args = ap.parse_args(argv)
    import numpy as np
    import pinocchio as pin

    server_path = Path(args.server)
    if not server_path.is_absolute():
        server_path = ROOT / server_path
    if not server_path.is_file():
        print(f"no kinserve binary at {server_path}", file=sys.stderr)
        return 2
    failures: List[str] = []
    compared = states_checked = 0
    try:
        with kinserve_server(server_path) as base:
            for k, (urdf, srdf) in enumerate(pairs()):
                label = f"{urdf.name} + {srdf.name}"
                name = f"srdf_{k}"
                doc = {"name": name, "urdf": urdf.read_text(), "srdf": srdf.read_text()}
                lenient = ""
                try:
                    d = call(base, "POST", "/v1/robots", doc)
                except RuntimeError as strict:
                    # An SRDF written for a fuller model: loaded with srdf_lenient, the elements
                    # naming what the URDF lacks skipped (as Pinocchio skips them).
                    try:
                        d = call(base, "POST", "/v1/robots", {**doc, "srdf_lenient": True})
                        lenient = f" (srdf_lenient: {len(d['warnings'])} skipped)"
                    except RuntimeError as e:
                        print(f"{label:55s} skipped: kinserve refuses it: {str(e)[:160]} "
                              f"(strict: {str(strict)[:80]})")
                        continue
                try:
                    model = pin.buildModelFromUrdf(str(urdf))
                    pin.loadReferenceConfigurations(model, str(srdf), False)
                except Exception as e:  # noqa: BLE001 - reported as a skip
                    print(f"{label:55s} skipped: Pinocchio cannot read it: {e}")
                    continue
                # the bound std::map gives entries with key() and data()
                refs = {str(e.key()): np.asarray(e.data()) for e in model.referenceConfigurations}
                given: Dict[str, Dict[str, float]] = {}
                for gs in ET.parse(srdf).getroot().iter("group_state"):
                    vals = {j.attrib["name"]: float(j.attrib["value"].split()[0]) for j in gs.iter("joint")}
                    given.setdefault(gs.attrib["name"], vals)
                joints = [j["name"] for j in d["joints"]]
                worst = 0.0
                for st in d["states"]:
                    sn = st["name"]
                    if sn not in refs:
                        failures.append(f"{label}: state {sn!r} is kinserve's but not Pinocchio's ({sorted(refs)})")
                        continue
                    ref = refs[sn]
                    for jn, v in given.get(sn, {}).items():
                        if jn not in joints or not model.existJointName(jn):
                            continue
                        j = model.joints[model.getJointId(jn)]
                        if j.nq == 2:  # continuous: (cos, sin)
                            pv = math.atan2(ref[j.idx_q + 1], ref[j.idx_q])
                        elif j.nq == 1:
                            pv = float(ref[j.idx_q])
                        else:
                            continue
                        kv = float(st["q"][joints.index(jn)])
                        diff = abs(math.remainder(kv - pv, 2 * math.pi)) if j.nq == 2 else abs(kv - pv)
                        worst = max(worst, diff)
                        if diff > args.tol:
                            failures.append(f"{label} state {sn!r} joint {jn}: kinserve {kv!r}, Pinocchio {pv!r}")
                    # q = the state's name is the state's q
                    a = call(base, "POST", f"/v1/robots/{name}/fk", {"q": sn})
                    b = call(base, "POST", f"/v1/robots/{name}/fk", {"q": st["q"]})
                    if a["poses"] != b["poses"]:
                        failures.append(f"{label} state {sn!r}: FK of q = {sn!r} differs from FK of its q")
                    states_checked += 1
                compared += 1
                print(f"{label:55s} {len(d['groups'])} groups, {len(d['states'])} states, "
                      f"max |Δ| {worst:.1e}{lenient}")
                call(base, "DELETE", f"/v1/robots/{name}")
    except ServerFailed as e:
        print(e, file=sys.stderr)
        return 2
    if failures:
        print(f"\n{len(failures)} failure(s):")
        for f in failures[:50]:
            print("  " + f)
        return 1
    if compared == 0:
        print("no URDF + SRDF pair could be compared", file=sys.stderr)
        return 1
    print(f"SRDF conformance: {states_checked} named states of {compared} example-robot-data robots agree with "
          f"Pinocchio's reference configurations (tolerance {args.tol:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
