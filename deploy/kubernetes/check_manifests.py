"""Checks that the manifests fit the server: run by validate.sh (PyYAML comes with
kubernetes-validate). Usage: check_manifests.py DEPLOY_DIR REPO_DIR"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any, Dict, List

import yaml

failures: List[str] = []


def check(ok: bool, what: str) -> None:
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def is_store(doc: Dict[str, Any]) -> bool:
    return bool(doc["metadata"].get("labels", {}).get("app.kubernetes.io/component") == "store")


def load(deploy: Path) -> Dict[str, Any]:
    """The server's resources by kind (the shared store's, redis.yaml, under "store:<kind>")."""
    kust = yaml.safe_load((deploy / "kustomization.yaml").read_text())
    out: Dict[str, Any] = {}
    for f in kust["resources"]:
        for doc in yaml.safe_load_all((deploy / f).read_text()):
            out[("store:" if is_store(doc) else "") + doc["kind"]] = doc
    return out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    deploy, repo = Path(sys.argv[1]), Path(sys.argv[2])
    res = load(deploy)
    for kind in ["Deployment", "Service", "HorizontalPodAutoscaler", "PodDisruptionBudget", "ConfigMap"]:
        check(kind in res, f"a {kind}")
    services = [
        doc
        for f in yaml.safe_load((deploy / "kustomization.yaml").read_text())["resources"]
        for doc in yaml.safe_load_all((deploy / f).read_text())
        if doc["kind"] == "Service" and not is_store(doc)
    ]
    dep = res["Deployment"]
    pod = dep["spec"]["template"]["spec"]
    labels = dep["spec"]["template"]["metadata"]["labels"]
    (c,) = pod["containers"]
    env = {e["name"]: e for e in c["env"]}
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}

    check(dep["spec"]["replicas"] >= 2, "at least 2 replicas")
    check(dep["spec"]["selector"]["matchLabels"].items() <= labels.items(), "the Deployment selects its pods")
    check(env["KINSERVE_HTTP_ADDR"]["value"] == f"0.0.0.0:{ports['http']}", "HTTP binds 0.0.0.0 on the http port")
    check(env["KINSERVE_GRPC_ADDR"]["value"] == f"0.0.0.0:{ports['grpc']}", "gRPC binds 0.0.0.0 on the grpc port")
    check("cpu" in c["resources"]["requests"] and "memory" in c["resources"]["requests"], "resource requests")
    check(c["readinessProbe"]["grpc"]["port"] == ports["grpc"], "native gRPC readiness probe on the gRPC port")
    check(c["livenessProbe"]["httpGet"]["path"] == "/healthz", "HTTP liveness probe on /healthz")
    threads = env["KINSERVE_THREADS"]["valueFrom"]["resourceFieldRef"]
    check(threads["resource"] == "limits.cpu", "CPU workers = the CPU limit")
    io_threads = env["KINSERVE_IO_THREADS"]["valueFrom"]["resourceFieldRef"]
    check(io_threads["resource"] == "limits.cpu", "async I/O threads = the CPU limit")

    # Termination: preStop + the server's drain fit in the grace period, and the drain
    # outlasts the longest request.
    pre = c["lifecycle"]["preStop"]["sleep"]["seconds"]
    drain = int(env["KINSERVE_SHUTDOWN_GRACE_MS"]["value"]) / 1000
    timeout = int(env["KINSERVE_REQUEST_TIMEOUT_MS"]["value"]) / 1000
    tgps = pod["terminationGracePeriodSeconds"]
    check(pre + drain < tgps, f"preStop {pre} s + drain {drain} s < terminationGracePeriodSeconds {tgps} s")
    check(drain > timeout, f"drain {drain} s > request timeout {timeout} s")
    check(int(env["KINSERVE_GRPC_MAX_CONNECTION_AGE_MS"]["value"]) > 0, "gRPC max connection age set")

    # Services and the rest select the pods.
    for s in services:
        sel = s["spec"]["selector"]
        check(sel.items() <= labels.items(), f"Service {s['metadata']['name']} selects the pods")
        for p in s["spec"]["ports"]:
            check(p["targetPort"] in ports, f"Service {s['metadata']['name']} targets a named container port")
    check(any(s["spec"].get("clusterIP") == "None" and s["spec"]["ports"][0]["targetPort"] == "grpc" for s in services),
          "a headless Service for gRPC")
    check(any(s["spec"]["ports"][0]["targetPort"] == "http" and s["spec"].get("clusterIP") != "None" for s in services),
          "a Service for HTTP")
    hpa = res["HorizontalPodAutoscaler"]
    check(hpa["spec"]["scaleTargetRef"]["name"] == dep["metadata"]["name"], "the HPA scales the Deployment")
    check(hpa["spec"]["metrics"][0]["resource"]["name"] == "cpu", "the HPA scales on CPU")
    check(hpa["spec"]["minReplicas"] >= 2, "the HPA keeps at least 2 replicas")
    pdb = res["PodDisruptionBudget"]
    check(pdb["spec"]["selector"]["matchLabels"].items() <= labels.items(), "the PDB selects the pods")
    cm = res["ConfigMap"]
    vols = {v["name"]: v for v in pod["volumes"]}
    mount = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    cm_vol = [n for n, v in vols.items() if v.get("configMap", {}).get("name") == cm["metadata"]["name"]]
    check(len(cm_vol) == 1 and mount.get(cm_vol[0]) == env["KINSERVE_EXTRA_ROBOTS_DIRS"]["value"],
          "the robots ConfigMap is mounted where KINSERVE_EXTRA_ROBOTS_DIRS points")

    # The shared store: a Redis StatefulSet on a PVC, append-only and fsynced, which the
    # server's KINSERVE_SHARED_STORE names through its Service.
    sts, ssvc = res.get("store:StatefulSet"), res.get("store:Service")
    check(sts is not None and ssvc is not None, "a StatefulSet and a Service for the shared store")
    if sts is not None and ssvc is not None:
        spod = sts["spec"]["template"]
        (rc,) = spod["spec"]["containers"]
        check(ssvc["spec"]["selector"].items() <= spod["metadata"]["labels"].items(), "the store's Service selects its pod")
        check(not (ssvc["spec"]["selector"].items() <= labels.items()), "the store's Service does not select the server's pods")
        check(sts["spec"]["replicas"] == 1, "one Redis primary")
        check(any(t["metadata"]["name"] == m["name"] for t in sts["spec"]["volumeClaimTemplates"]
                  for m in rc["volumeMounts"]), "the store's data is on a PersistentVolumeClaim")
        args = rc["args"]
        check("--appendonly" in args and args[args.index("--appendonly") + 1] == "yes", "Redis appendonly yes")
        check("--appendfsync" in args and args[args.index("--appendfsync") + 1] == "always", "Redis appendfsync always")
        sport = ssvc["spec"]["ports"][0]["port"]
        want = f"redis://{ssvc['metadata']['name']}:{sport}/0"
        check(env.get("KINSERVE_SHARED_STORE", {}).get("value") == want, f"KINSERVE_SHARED_STORE is {want}")

    binary = Path(os.environ.get("KINSERVE_BIN", repo / "target" / "release" / "kinserve"))
    if not binary.exists():
        print(f"note: no kinserve binary at {binary}: skipped the checks against the server")
    else:
        helptext = subprocess.run([str(binary), "--help"], capture_output=True, text=True, check=True).stdout
        known = set(re.findall(r"env: (KINSERVE_[A-Z_]+)", helptext))
        for name in env:
            check(name in known, f"kinserve knows {name}")
        with tempfile.TemporaryDirectory() as tmp:
            for key, text in cm["data"].items():
                (Path(tmp) / key).write_text(text)
            hp, gp = free_port(), free_port()
            proc = subprocess.Popen(
                [str(binary), "--robots-dir", str(repo / "robots"), "--extra-robots-dir", tmp,
                 "--http-addr", f"127.0.0.1:{hp}", "--grpc-addr", f"127.0.0.1:{gp}", "--log", "warn"],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            )
            try:
                up = False
                for _ in range(300):
                    if proc.poll() is not None:
                        break
                    try:
                        with urllib.request.urlopen(f"http://127.0.0.1:{hp}/readyz", timeout=1):
                            up = True
                            break
                    except OSError:
                        time.sleep(0.05)
                log = "" if up else (proc.stdout.read().decode() if proc.stdout and proc.poll() is not None else "")
                check(up, "kinserve starts with the ConfigMap's robots" + (f": {log}" if log else ""))
                for key in cm["data"]:
                    name = key.removesuffix(".urdf").removesuffix(".dh.json")
                    try:
                        with urllib.request.urlopen(f"http://127.0.0.1:{hp}/v1/robots/{name}", timeout=5) as r:
                            d = json.load(r)
                        check(d["bundled"] and d["dof"] > 0, f"robot {name} from the ConfigMap is served ({d['dof']} DOF)")
                    except OSError as e:
                        check(False, f"robot {name} from the ConfigMap is served ({e})")
            finally:
                proc.send_signal(signal.SIGTERM)
                proc.wait(timeout=20)
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
