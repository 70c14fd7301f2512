#!/usr/bin/env bash
# Supply-chain checks of the dependency tree with cargo-deny (config: deny.toml):
#
#   * always:  cargo deny check licenses bans sources
#   * advisories (the RustSec database, what `cargo audit` checks too): only when the
#     database can be fetched, or a copy fetched earlier is on this machine (then
#     checked against that copy, and its age is printed). Otherwise the step is
#     skipped, saying so and why; it does not fail the run.
#
# Installs cargo-deny (`cargo install --locked`, a build from source of a few
# minutes) when it is missing. Exit status: non-zero when a check fails.
# One status line per check goes to ${CARGO_TARGET_DIR:-target}/deny-status.txt
# (ok / SKIPPED and why), which .ci/run prints in its summary.
#
#   bash tools/deny.sh
set -euo pipefail
cd "$(dirname "$0")/.."

CARGO_DENY_VERSION=${CARGO_DENY_VERSION:-0.20.2}
ADVISORY_DB=${ADVISORY_DB:-https://github.com/rustsec/advisory-db}
STATUS="${CARGO_TARGET_DIR:-target}/deny-status.txt"
mkdir -p "$(dirname "$STATUS")"
: >"$STATUS"
status() { echo "$*" >>"$STATUS"; }

if ! cargo deny --version >/dev/null 2>&1; then
    echo "== installing cargo-deny $CARGO_DENY_VERSION (cargo install --locked)"
    t0=$(date +%s)
    cargo install --locked cargo-deny --version "$CARGO_DENY_VERSION"
    echo "   installed in $(($(date +%s) - t0)) s"
fi
echo "== $(cargo deny --version)"

echo "== cargo deny check licenses bans sources"
cargo deny --log-level warn check --hide-inclusion-graph licenses bans sources
status "ok      licenses, bans, sources"

echo "== cargo deny check advisories"
if probe=$(timeout 20 git ls-remote "$ADVISORY_DB" HEAD 2>&1); then
    cargo deny --log-level warn check advisories
    status "ok      advisories (RustSec database fetched now)"
else
    why=$(printf '%s\n' "$probe" | tail -1)
    # A database fetched earlier (cargo-deny keeps it under $CARGO_HOME/advisory-dbs).
    db=$(find "${CARGO_HOME:-$HOME/.cargo}/advisory-dbs" -mindepth 1 -maxdepth 1 -type d 2>/dev/null | head -1 || true)
    if [ -n "$db" ]; then
        echo "   the advisory database cannot be fetched ($why);"
        echo "   checking against the copy in $db, last updated $(git -C "$db" log -1 --format=%cs 2>/dev/null || echo '(unknown)')"
        updated=$(git -C "$db" log -1 --format=%cs 2>/dev/null || echo 'unknown date')
        cargo deny --log-level warn check --disable-fetch advisories
        status "ok      advisories against a local copy of the RustSec database, last updated $updated (database unreachable)"
    else
        echo "   SKIPPED: the RustSec advisory database ($ADVISORY_DB) cannot be fetched"
        echo "   from this machine ($why), and no copy of it is on this machine."
        echo "   Licenses, bans and sources were checked; known vulnerabilities were NOT."
        status "SKIPPED advisories: RustSec database unreachable and no local copy; known vulnerabilities NOT checked"
    fi
fi
