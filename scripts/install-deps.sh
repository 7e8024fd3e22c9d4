#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# install-deps.sh: the Debian packages libmwidth needs (run as root, or it uses
# sudo). Idempotent.
#   install-deps.sh        what building and running need: the library, the
#                          daemon, the Python package and `make test` (the
#                          README's first command); tests of tools it does not
#                          install (umockdev, qemu, ...) skip and say why
#   install-deps.sh --ci   also the quality gates' toolchains: umockdev for the
#                          USB/GPIO emulation, valgrind, clang and its
#                          sanitizer runtimes, cppcheck, rt-tests (cyclictest),
#                          the Arm toolchain and qemu, libabigail (.ci/run)
# Supported: Debian 12 (bookworm). On any other system it names the packages
# and exits 1 without touching the package configuration.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive

CI=0
case "${1:-}" in
    --ci) CI=1 ;;
    "") ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown option $1 (--ci, or nothing)" >&2; exit 2 ;;
esac

# the Debian package names (libgpiod v2 is in bookworm-backports)
PACKAGES=(
    build-essential pkg-config liblapacke-dev libopenblas0-pthread cmake
    libusb-1.0-0-dev libinih-dev libsystemd-dev systemd python3-venv
)
CI_PACKAGES=(
    umockdev libumockdev-dev gir1.2-umockdev-1.0 python3-gi
    valgrind clang libclang-rt-14-dev cppcheck rt-tests abigail-tools
    gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
)
BACKPORTS_PACKAGES=(libgpiod-dev)
[ "$CI" -eq 1 ] && PACKAGES+=("${CI_PACKAGES[@]}")

OS_RELEASE=${OS_RELEASE:-/etc/os-release}   # another file only to test this check
os_id="" os_version=""
if [ -r "$OS_RELEASE" ]; then
    # shellcheck disable=SC1090
    os_id=$(. "$OS_RELEASE" && echo "${ID:-}")
    os_version=$(. "$OS_RELEASE" && echo "${VERSION_ID:-}")
fi
if [ "$os_id" != debian ] || [ "$os_version" != 12 ]; then
    {
        echo "install-deps.sh: supported on Debian 12 (bookworm) only; this is ${os_id:-an unknown system}${os_version:+ $os_version} ($OS_RELEASE)."
        echo "Install the equivalents of these Debian packages with your package manager:"
        echo "    ${PACKAGES[*]}"
        echo "    ${BACKPORTS_PACKAGES[*]} (libgpiod >= 2.0)"
        echo "then create the Python environment with: make venv"
    } >&2
    exit 1
fi

SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"

# libgpiod v2 comes from bookworm-backports: derive its entry from the existing one.
if ! grep -rqs 'bookworm-backports' /etc/apt/sources.list /etc/apt/sources.list.d/; then
    uri=$(awk '/^URIs:/ && /debian\/?$/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
    [ -n "$uri" ] || uri="http://deb.debian.org/debian"
    printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
        "$uri" | $SUDO tee /etc/apt/sources.list.d/backports.sources >/dev/null
fi
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${PACKAGES[@]}" >/dev/null
$SUDO apt-get install -y -qq --no-install-recommends -t bookworm-backports \
    "${BACKPORTS_PACKAGES[@]}" >/dev/null
