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

# Our wire-compatible message packages stand in for ROS packages Debian lacks. Where a ROS
# installation provides a package of the same name, build the real one's consumers against it:
# ignore ours (CATKIN_IGNORE with a marker line), and take our marker away once it is gone again.
overlay_msgs=(control_msgs ur_msgs ur_dashboard_msgs controller_manager_msgs object_recognition_msgs moveit_msgs)
ignore_marker="# written by scripts/setup.sh: the system provides this package"
under_root() { case "$1" in "$root"|"$root"/*) return 0 ;; *) return 1 ;; esac; }
without_root() {  # a colon-separated path list without the entries inside this workspace
  local out="" entry
  local IFS=:
  for entry in $1; do
    [ -n "$entry" ] && ! under_root "$(realpath -m "$entry")" && out="${out:+$out:}$entry"
  done
  echo "$out"
}
system_provides() {
  local name="$1" found prefix
  local pkg_path prefix_path
  pkg_path="$(without_root "${ROS_PACKAGE_PATH:-}")"
  prefix_path="$(without_root "${CMAKE_PREFIX_PATH:-}")"
  # rospack: the ROS package path of the environment (minus ours); no cache, nothing under $HOME.
  found="$(ROS_PACKAGE_PATH="$pkg_path" CMAKE_PREFIX_PATH="$prefix_path" ROS_CACHE_TIMEOUT=0 \
           ROS_HOME="$root/build/ros_home" rospack find "$name" 2>/dev/null || true)"
  if [ -n "$found" ] && ! under_root "$(realpath -m "$found")"; then return 0; fi
  # The install prefixes catkin's find_package looks in: a manifest or a CMake config there.
  local IFS=:
  for prefix in $prefix_path /opt/ros/* /usr/local /usr; do
    [ -n "$prefix" ] && ! under_root "$(realpath -m "$prefix")" || continue
    if [ -f "$prefix/share/$name/package.xml" ] || [ -f "$prefix/share/$name/cmake/${name}Config.cmake" ]; then
      return 0
    fi
  done
  return 1
}
mkdir -p build/ros_home
for name in "${overlay_msgs[@]}"; do
  ignore="src/$name/CATKIN_IGNORE"
  if system_provides "$name"; then
    if [ ! -f "$ignore" ]; then
      echo "setup: the system provides $name; leaving src/$name out of the build"
      echo "$ignore_marker" > "$ignore"
    fi
    # What an earlier build of ours generated would still shadow the system's package.
    rm -rf "build/$name" "devel/include/$name" "devel/share/$name" "devel/lib/pkgconfig/$name.pc" \
           devel/lib/python3*/dist-packages/"$name" devel/share/*/ros/"$name"
  elif [ -f "$ignore" ] && grep -qxF "$ignore_marker" "$ignore"; then
    echo "setup: the system no longer provides $name; building src/$name again"
    rm -f "$ignore"
  fi
done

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
