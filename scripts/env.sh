# Sourced by scripts/test and scripts/run: the built workspace's environment (after scripts/setup).
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck disable=SC1091
source "$ROOT/.venv/bin/activate"
# colcon's setup.bash reads unset variables
set +u
# shellcheck disable=SC1091
source "$ROOT/install/setup.bash"
set -u
export ROS_LOG_DIR=${ROS_LOG_DIR:-$ROOT/log/ros}
# numba's cache=True does not notice a change in a jitted callee defined in another module, so the cache
# directory is keyed by the hash of the whole core's source: any change starts from a fresh cache.
if [[ -z ${NUMBA_CACHE_DIR:-} ]]; then
  _src_hash=$(cd "$ROOT" && find src/hydro -name '*.py' -print0 | LC_ALL=C sort -z | xargs -0 cat | sha256sum | cut -c1-12)
  export NUMBA_CACHE_DIR=$ROOT/build/numba-cache/$_src_hash
  find "$ROOT/build/numba-cache" -mindepth 1 -maxdepth 1 -type d ! -name "$_src_hash" -exec rm -rf {} + 2>/dev/null || true
  unset _src_hash
fi
# Fast DDS participant profile of every hydro process: a dead process leaves the graph 2 s after its last
# announcement, not 20 s (the reasons are in the file). The caller's choice wins.
if [[ -z ${FASTRTPS_DEFAULT_PROFILES_FILE:-} && -f $ROOT/install/hydro_bringup/share/hydro_bringup/config/fastdds.xml ]]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE=$ROOT/install/hydro_bringup/share/hydro_bringup/config/fastdds.xml
fi
