#!/usr/bin/env bash
# Offline validation of the Kubernetes manifests (no cluster needed):
#  1. kubernetes-validate (bundled OpenAPI schemas, --strict: unknown fields are
#     errors) against the oldest and newest Kubernetes versions we support;
#  2. check_manifests.py: consistency with the server (ports, env variables that
#     `kinserve --help` knows, termination timing, selectors) and the ConfigMap's
#     robots loaded by a real kinserve (KINSERVE_BIN, default target/release/kinserve;
#     skipped with a note when no binary exists).
#   K8S_VENV  the venv (default: target/k8s-validate-venv)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$repo/target}"
venv="${K8S_VENV:-$target/k8s-validate-venv}"
"${PYTHON:-python3}" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "kubernetes-validate==1.37.0"
manifests=()
while IFS= read -r f; do manifests+=("$here/$f"); done < <(
    "$venv/bin/python" -c 'import sys, yaml; print("\n".join(yaml.safe_load(open(sys.argv[1]))["resources"]))' \
        "$here/kustomization.yaml")
# 1.30: the oldest with the preStop `sleep` action on by default; 1.37: the newest schema.
for version in 1.30.0 1.37.0; do
    echo "== kubernetes-validate --strict -k $version"
    "$venv/bin/kubernetes-validate" --strict --kubernetes-version "$version" "${manifests[@]}"
done
echo "== consistency with the server"
bin="${KINSERVE_BIN:-$target/release/kinserve}"
[[ -e "$bin" ]] && bin="$(realpath "$bin")"
KINSERVE_BIN="$bin" "$venv/bin/python" "$here/check_manifests.py" "$here" "$repo"
