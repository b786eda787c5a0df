#!/bin/bash
# What the web crate's browser test (tests/browser.rs → tests/browser.mjs) needs beyond Rust:
# Debian's Chromium (/usr/bin/chromium) and the npm packages of crates/web/package-lock.json
# (three.js for the page's 3D view, playwright-core to drive the browser), from the npm registry
# with the machine's Node.js. Idempotent; runs as root from the repository root. It prints a
# notice instead of failing: under CI the browser test then fails and names what is missing.
set -u
cd "$(dirname "$0")/../.." || exit 0
export DEBIAN_FRONTEND=noninteractive

if [ ! -x /usr/bin/chromium ]; then
    if ! apt-get install -y -qq chromium >/dev/null 2>&1; then
        apt-get update -qq >/dev/null 2>&1
        apt-get install -y -qq chromium >/dev/null 2>&1 \
            || echo "web ci-setup: notice: could not install Debian's chromium (apt-get install -y chromium)"
    fi
fi
[ -x /usr/bin/chromium ] && echo "web ci-setup: $(/usr/bin/chromium --version 2>/dev/null | head -1)"

if ! command -v npm >/dev/null 2>&1; then
    apt-get install -y -qq nodejs npm >/dev/null 2>&1 \
        || echo "web ci-setup: notice: could not install Node.js and npm (apt-get install -y nodejs npm)"
fi
if command -v npm >/dev/null 2>&1; then
    if npm ci --prefix crates/web --no-audit --no-fund --loglevel=error >/dev/null; then
        echo "web ci-setup: npm packages installed in crates/web/node_modules (node $(node --version))"
    else
        echo "web ci-setup: notice: npm ci --prefix crates/web failed"
    fi
fi
exit 0
