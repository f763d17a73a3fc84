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
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$ROOT/build/numba-cache}
