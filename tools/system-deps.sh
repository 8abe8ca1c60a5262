#!/usr/bin/env bash
# Installs the Debian packages relief-wgpu needs, when they are missing:
# lavapipe (mesa-vulkan-drivers + libvulkan1), glslangValidator, Xvfb for the viewer tests,
# Chromium for the web page's tests, and Node.js (with npm) for `relief-wgpu web`'s shader
# translator where the machine has no node of its own.
# As root it runs apt-get; otherwise it prints the exact command and fails.
set -euo pipefail
packages=(mesa-vulkan-drivers libvulkan1 glslang-tools xvfb chromium)
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
python3 -c "import venv, ensurepip" 2>/dev/null || missing+=(python3-venv)
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "relief-wgpu needs: ${missing[*]} (a Vulkan driver, glslangValidator, Xvfb, Chromium, Node.js); install them with your package manager." >&2
  exit 1
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "relief-wgpu needs Debian packages that are missing. Run:" >&2
  echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi
echo "installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
