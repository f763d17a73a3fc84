# Sourced by scripts/test and scripts/run: the built workspace's environment (after scripts/setup).
# Leaves the caller's shell options as they were and defines no variables beyond the exported ones.
_hydro_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
case $- in *u*) _hydro_nounset=1 ;; *) _hydro_nounset=0 ;; esac
# colcon's setup.bash and the venv's activate read unset variables
set +u
# shellcheck disable=SC1091
source "$_hydro_root/.venv/bin/activate"
# shellcheck disable=SC1091
source "$_hydro_root/install/setup.bash"
export ROS_LOG_DIR=${ROS_LOG_DIR:-$_hydro_root/log/ros}
# numba's cache=True does not notice a change in a jitted callee defined in another module, so the cache
# directory is keyed by the hash of the core's source: any change starts from a fresh cache (~25 s of CPU
# to compile again). Less the design tools (src/hydro/design, the top layer: no compiled code, and nothing
# compiled imports it), so an edit of a map's figures or reports does not recompile the loop.
if [[ -z ${NUMBA_CACHE_DIR:-} ]]; then
  _hydro_src_hash=$(cd "$_hydro_root" && find src/hydro -path src/hydro/design -prune -o -name '*.py' -print0 | LC_ALL=C sort -z | xargs -0 cat | sha256sum | cut -c1-12)
  export NUMBA_CACHE_DIR=$_hydro_root/build/numba-cache/$_hydro_src_hash
  # caches of other source versions are pruned once unused for a day: a process of another version may be
  # running from its cache right now (deleting them at once broke a concurrent run)
  find "$_hydro_root/build/numba-cache" -mindepth 1 -maxdepth 1 -type d ! -name "$_hydro_src_hash" -mmin +1440 -exec rm -rf {} + 2>/dev/null || true
  unset _hydro_src_hash
fi
# Fast DDS participant profile of every hydro process: a dead process leaves the graph 2 s after its last
# announcement, not 20 s (the reasons are in the file). The caller's choice wins.
if [[ -z ${FASTRTPS_DEFAULT_PROFILES_FILE:-} && -f $_hydro_root/install/hydro_bringup/share/hydro_bringup/config/fastdds.xml ]]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE=$_hydro_root/install/hydro_bringup/share/hydro_bringup/config/fastdds.xml
fi
[[ $_hydro_nounset == 1 ]] && set -u
unset _hydro_root _hydro_nounset
