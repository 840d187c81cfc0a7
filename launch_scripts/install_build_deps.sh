#!/usr/bin/env bash
# Installs what the build needs beside the Rust toolchain, if it is missing: OpenSSL's headers
# and pkg-config, for DDS Security (rustdds's `security` feature links the system OpenSSL).
# Debian and Ubuntu: apt-get, as root. Called by the demo, tests/run_all.sh and .ci/run.
set -euo pipefail
if command -v pkg-config > /dev/null && pkg-config --exists openssl; then
    exit 0
fi
if [[ $(id -u) -ne 0 ]] || ! command -v apt-get > /dev/null; then
    echo "the build needs OpenSSL's headers and pkg-config: install libssl-dev and pkg-config" >&2
    exit 1
fi
apt-get update -qq && apt-get install -y -qq libssl-dev pkg-config > /dev/null
