#!/bin/sh
# Fetches LinuxCNC's real headers (Debian's linuxcnc-uspace-dev) into DIR (default
# build/linuxcnc) without installing the package or its dependencies: apt-get download, then
# dpkg -x. Prints the include directory.
set -eu
dir="${1:-build/linuxcnc}"
if [ ! -f "$dir/usr/include/linuxcnc/kinematics.h" ]; then
    mkdir -p "$dir"
    tmp="$(mktemp -d)"
    if ! (cd "$tmp" && apt-get download linuxcnc-uspace-dev >/dev/null 2>&1); then
        # A fresh machine has no package lists yet: fetch them once, then try again.
        apt-get update >/dev/null 2>&1 || true
        (cd "$tmp" && apt-get download linuxcnc-uspace-dev >/dev/null)
    fi
    dpkg -x "$tmp"/linuxcnc-uspace-dev_*.deb "$dir"
    rm -rf "$tmp"
fi
echo "$dir/usr/include/linuxcnc"
