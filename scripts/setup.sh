#!/usr/bin/env bash
# Installs what illume needs on Debian/Ubuntu and is not there yet:
#   Vulkan loader, Mesa lavapipe (CPU Vulkan), the Khronos validation layer, and what the shaderc
#   crate's source build of glslang needs (cmake, python3, g++).
# As root it runs apt-get; with sudo it runs sudo apt-get; otherwise it prints what to install and
# fails. Safe to run again: it does nothing when everything is present.
set -euo pipefail

packages=(libvulkan1 mesa-vulkan-drivers vulkan-validationlayers cmake python3 g++)
missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found; install Rust first (https://rustup.rs)" >&2
    exit 1
fi
if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi

echo "setup: installing ${missing[*]}" >&2
if [ "$(id -u)" -eq 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >&2
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >&2
else
    echo "setup: missing packages and no root or passwordless sudo; run:" >&2
    echo "    sudo apt-get install ${missing[*]}" >&2
    exit 1
fi
