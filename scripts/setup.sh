#!/usr/bin/env bash
# Installs what illume needs on Debian/Ubuntu and is not there yet:
#   the Vulkan loader, Mesa lavapipe (CPU Vulkan), the Khronos validation layer, and the system's
#   shaderc with the glslang and SPIRV-Tools static libraries it links with (crates/shaderc-link).
# Where the distribution has no shaderc packages, it installs what the shaderc crate's source build
# of glslang needs instead (cmake, python3, g++, git: about 7 minutes more on the first build).
# As root it runs apt-get; with sudo it runs sudo apt-get; otherwise it prints what to install and
# fails. Safe to run again: it does nothing when everything is present.
set -euo pipefail

vulkan=(libvulkan1 mesa-vulkan-drivers vulkan-validationlayers)
shaderc=(libshaderc-dev glslang-dev spirv-tools)
source_build=(cmake python3 g++ git)

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
missing_of() { local p; for p in "$@"; do installed "$p" || echo "$p"; done; }

if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found; install Rust first (https://rustup.rs)" >&2
    exit 1
fi
missing=($(missing_of "${vulkan[@]}" "${shaderc[@]}"))
if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
    apt=(env DEBIAN_FRONTEND=noninteractive apt-get)
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    apt=(sudo DEBIAN_FRONTEND=noninteractive apt-get)
else
    echo "setup: missing packages and no root or passwordless sudo; run:" >&2
    echo "    sudo apt-get install ${missing[*]}" >&2
    exit 1
fi
"${apt[@]}" update -qq
# The system's shaderc where the distribution packages it (Debian 12, Ubuntu 22.04 and later), else
# the source build's tools.
if ! apt-cache show "${shaderc[@]}" >/dev/null 2>&1; then
    echo "setup: no system shaderc packages here; the first build compiles glslang from source" >&2
    missing=($(missing_of "${vulkan[@]}" "${source_build[@]}"))
fi
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup: installing ${missing[*]}" >&2
"${apt[@]}" install -y -qq "${missing[@]}" >&2
