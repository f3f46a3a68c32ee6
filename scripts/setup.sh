#!/usr/bin/env bash
# Installs what the workspace needs and builds it; safe to run again (each step is skipped
# when its result is already there and up to date).
#   1. Debian packages (ROS 1 from Debian) via apt, after an apt-get update
#   2. .venv from /usr/bin/python3 --system-site-packages, with the pinned PyPI packages
#   3. catkin_make --source . into build/ and devel/
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
stamp_dir=".venv/.stamps"

apt_list() { grep -vE '^\s*(#|$)' scripts/apt-packages.txt; }

missing=()
for p in $(apt_list); do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  sudo_cmd=""; [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv from /usr/bin/python3 (with system site packages)"
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
# PyPI packages such as example-robot-data ship package.xml files; keep catkin out of .venv.
touch .venv/CATKIN_IGNORE
mkdir -p "$stamp_dir"
req_hash=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ ! -f "$stamp_dir/requirements.$req_hash" ]; then
  echo "setup: installing pinned Python packages into .venv"
  .venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt
  rm -f "$stamp_dir"/requirements.*
  touch "$stamp_dir/requirements.$req_hash"
fi

# catkin_make is incremental by itself; it regenerates messages only when they change.
mkdir -p runs bench/results
touch runs/CATKIN_IGNORE
export PATH="$root/.venv/bin:$PATH"
if ! catkin_make --source . -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=OFF \
     > build.log 2>&1; then
  tail -40 build.log
  echo "setup: catkin_make failed (full log in build.log)" >&2
  exit 1
fi
echo "setup: workspace ready (source .venv/bin/activate && source devel/setup.bash)"
