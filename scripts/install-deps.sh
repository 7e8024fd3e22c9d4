#!/usr/bin/env bash
# install-deps.sh: system and Python packages libmwidth needs to build, test and
# benchmark on Debian bookworm (run as root). Idempotent; used by .ci/run and README.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"

# libgpiod v2 comes from bookworm-backports: derive its entry from the existing one.
if ! grep -rqs 'bookworm-backports' /etc/apt/sources.list /etc/apt/sources.list.d/; then
    uri=$(awk '/^URIs:/ && /debian\/?$/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
    [ -n "$uri" ] || uri="http://deb.debian.org/debian"
    printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
        "$uri" | $SUDO tee /etc/apt/sources.list.d/backports.sources >/dev/null
fi
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
    build-essential pkg-config liblapacke-dev libopenblas0-pthread \
    libusb-1.0-0-dev umockdev libumockdev-dev gir1.2-umockdev-1.0 python3-gi \
    valgrind clang libclang-rt-14-dev cppcheck rt-tests python3-venv \
    libinih-dev libsystemd-dev systemd \
    gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm >/dev/null
$SUDO apt-get install -y -qq --no-install-recommends -t bookworm-backports \
    libgpiod-dev >/dev/null
