#!/usr/bin/env bash
# Installs what ASA needs on a fresh Debian machine, and nothing twice.
#
# Every step checks first and returns at once when its part is present, so
# `make run` / `make test` stay fast after the first time. Parts:
#   apt       system libraries (Mesa lavapipe for wgpu), curl for the server tests, ffmpeg for
#             `asa export`, Chromium for the browser tests
#   mujoco    libmujoco.so from the PyPI `mujoco` wheel, at the version mujoco-rs binds
#   npm       client_web's packages, from its committed lockfile
#   venv      a Python virtual environment for interop tests (requirements-interop.txt)
#   vuer      the official Vuer web clients of three generations (from the PyPI `vuer` wheels:
#             0.1.6, 0.0.60, 0.0.32rc7) for the browser tests
#   lerobot   LeRobot 0.4.4 with torch in .venv-lerobot (several GB; only when named: the lab
#             loop of scripts/lerobot_loop.sh and `asa policy serve --lerobot`, not `make test`)
# Usage: scripts/setup.sh [apt|mujoco|npm|venv|vuer|lerobot ...]   (no argument: all but lerobot)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

log() { printf '[setup] %s\n' "$*" >&2; }

# System packages the build and the tests load at run time.
APT_PACKAGES=(
  mesa-vulkan-drivers libvulkan1          # wgpu on CPU: Vulkan through lavapipe
  libegl1 libegl-mesa0 libgl1-mesa-dri    # wgpu's GL fallback
  curl                                    # TLS checks of `asa serve` in the tests
  chromium                                # the browser tests (driven by playwright-core)
  ffmpeg                                  # `asa export`'s video encoder (H.264 through libx264)
)

step_apt() {
  local missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  log "apt: installing ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# The MuJoCo version is the build metadata of the mujoco-rs version in Cargo.lock
# (e.g. 7.0.0+mj-3.17.0 -> 3.17.0): the library always matches the bindings.
mujoco_version() {
  local v
  v=$(grep -A1 '^name = "mujoco-rs"$' Cargo.lock 2>/dev/null | sed -n 's/^version = ".*+mj-\(.*\)"$/\1/p')
  [ -n "$v" ] || { log "mujoco: no mujoco-rs version with +mj-X.Y.Z in Cargo.lock"; exit 1; }
  echo "$v"
}

step_mujoco() {
  local v lib dir=.mujoco/lib
  v=$(mujoco_version)
  lib="$dir/libmujoco.so.$v"
  if [ -f "$lib" ] && [ "$(readlink "$dir/libmujoco.so" 2>/dev/null)" = "libmujoco.so.$v" ]; then
    return 0
  fi
  log "mujoco: fetching libmujoco $v from the PyPI wheel"
  local tmp
  tmp=$(mktemp -d)
  python3 -m pip download --quiet --no-deps "mujoco==$v" -d "$tmp" \
    --python-version 3.11 --only-binary=:all: --platform manylinux_2_28_x86_64
  mkdir -p "$dir"
  rm -f "$dir"/libmujoco.so*
  python3 - "$tmp" "$dir" "$v" <<'PY'
import glob, shutil, sys, zipfile
tmp, dest, version = sys.argv[1:]
wheels = glob.glob(f"{tmp}/mujoco-{version}-*.whl")
if not wheels:
    sys.exit(f"no mujoco {version} wheel downloaded")
name = f"mujoco/libmujoco.so.{version}"
with zipfile.ZipFile(wheels[0]) as z, z.open(name) as src, open(f"{dest}/libmujoco.so.{version}", "wb") as out:
    shutil.copyfileobj(src, out)
PY
  ln -s "libmujoco.so.$v" "$dir/libmujoco.so"
  rm -rf "$tmp"
}

# npm ci only when the lockfile changed since the last install.
step_npm() {
  [ -f client_web/package-lock.json ] || return 0
  local stamp=client_web/node_modules/.asa-lock-sha
  local sha
  sha=$(sha256sum client_web/package-lock.json | cut -d' ' -f1)
  [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sha" ] && return 0
  log "npm: installing client_web packages from package-lock.json"
  (cd client_web && npm ci --no-audit --no-fund --loglevel=error)
  echo "$sha" >"$stamp"
}

# A venv is rebuilt when its requirements file changes: .venv (the interop peers) and
# .venv-openpi (openpi-client, which needs numpy<2).
venv_from() {
  local req=$1 venv=$2
  [ -f "$req" ] || return 0
  local stamp=$venv/.asa-req-sha sha
  sha=$(sha256sum "$req" | cut -d' ' -f1)
  [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sha" ] && return 0
  log "venv: installing $req into $venv"
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet -r "$req"
  echo "$sha" >"$stamp"
}
step_venv() {
  venv_from tests/requirements-interop.txt .venv
  venv_from tests/requirements-openpi.txt .venv-openpi
}
step_lerobot() {
  venv_from tests/requirements-lerobot.txt .venv-lerobot
}

# The official Vuer client ships only inside the Python package: take its client_build/ out of
# each generation's wheel (no dependencies installed) for the browser tests to serve.
# 0.1.6 bundles the 0.0.98+ client (vuer 0.1.x), 0.0.60 is xr_teleoperate's / televuer's,
# 0.0.32rc7 OpenTeleVision's.
VUER_VERSIONS=(0.1.6 0.0.60 0.0.32rc7)
step_vuer() {
  local v
  for v in "${VUER_VERSIONS[@]}"; do vuer_bundle "$v"; done
}

vuer_bundle() {
  local version=$1
  local dest=client_web/.cache/vuer-$version
  [ -f "$dest/client_build/index.html" ] && return 0
  log "vuer: fetching the client bundle of vuer $version from its PyPI wheel"
  local tmp
  tmp=$(mktemp -d)
  python3 -m pip download --quiet --no-deps "vuer==$version" -d "$tmp" --only-binary=:all:
  rm -rf "$dest"
  mkdir -p "$dest"
  python3 - "$tmp" "$dest" "$version" <<'PY'
import glob, os, sys, zipfile
tmp, dest, version = sys.argv[1:]
wheels = glob.glob(f"{tmp}/vuer-{version}-*.whl")
if not wheels:
    sys.exit(f"no vuer {version} wheel downloaded")
prefix = "vuer/client_build/"
with zipfile.ZipFile(wheels[0]) as z:
    for name in z.namelist():
        rel = name[len("vuer/"):]
        # Source maps are half of some bundles and nothing the browser needs.
        if not name.startswith(prefix) or name.endswith("/") or name.endswith(".map") or ".." in rel.split("/"):
            continue
        out = os.path.join(dest, rel)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        with z.open(name) as src, open(out, "wb") as f:
            f.write(src.read())
PY
  rm -rf "$tmp"
  [ -f "$dest/client_build/index.html" ] || { log "vuer: no client_build/index.html in the $version wheel"; exit 1; }
}

steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(apt mujoco npm venv vuer)
for s in "${steps[@]}"; do
  case "$s" in
    apt|mujoco|npm|venv|vuer|lerobot) "step_$s" ;;
    *) log "unknown step '$s' (expected apt, mujoco, npm, venv, vuer or lerobot)"; exit 2 ;;
  esac
done
