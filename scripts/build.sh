#!/usr/bin/env bash
# `make build`'s colcon step (the Makefile runs it once .venv exists). See --help.
set -o pipefail
if [ "${1:-}" = --help ] || [ "${1:-}" = -h ]; then
  printf '%s\n' 'usage: scripts/build.sh [--force]   (make build; make build FORCE=1)' '' \
    'Build the packages of src/ into install/ with colcon (symlink install; log build/colcon.out), unless nothing changed since the last build that succeeded: the same files of src/ and config/ (path, size, modification time), the same scripts/build.sh and the same Python environment (.venv/.installed).' '' \
    'A build prints each package as it starts and ends, and a line every AUV_BUILD_TICK s (default 20) while a package takes long. --force builds whatever the stamp (install/.auv-build-inputs) says. A clean clone has no stamp, so it builds everything.'
  exit 0
fi
force=0
case "${1:-}" in
  '') ;;
  --force) force=1 ;;
  *) echo "scripts/build.sh: unknown argument ${1} (see --help)" >&2; exit 2 ;;
esac
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root" || exit 2
stamp=install/.auv-build-inputs
tick="${AUV_BUILD_TICK:-20}"

# What a build reads: every file of src/ and config/ but what Python and the build write
# there (byte code, egg-info, the resolved scenarios of auv_bringup/setup.py), this
# script, and the venv's install stamp. A file added or removed changes the list too.
inputs() {
  find src config -name __pycache__ -prune -o -name '*.egg-info' -prune \
      -o -path src/auv_bringup/resolved -prune -o -name '*.pyc' -o -type f \
      -printf '%p %s %T@\n' | LC_ALL=C sort
  find scripts/build.sh .venv/.installed -printf '%p %s %T@\n' 2>/dev/null
}
sum="$(inputs | sha256sum | cut -d' ' -f1)"
if [ "$force" = 0 ] && [ -f install/setup.bash ] && [ "$(cat "$stamp" 2>/dev/null)" = "$sum" ]; then
  echo "   up to date: nothing in src/ or config/ changed since the last build; skipped (make build FORCE=1 builds anyway)"
  exit 0
fi
why="$([ -f install/setup.bash ] || echo 'no install/ yet')"
why="${why:-$([ "$force" = 1 ] && echo 'forced' || { [ -f "$stamp" ] && echo 'src/ or config/ changed' || echo 'no stamp of a finished build'; })}"
echo "   building ($why)"
rm -f "$stamp"
mkdir -p build

# colcon's lines as they come, and one every $tick s naming the packages still building.
progress() {
  local line name now last=$SECONDS status
  declare -A began=()
  while :; do
    IFS= read -r -t "$tick" line
    status=$?
    if [ "$status" -eq 0 ]; then
      case "$line" in
        'Starting >>> '*) name="${line#Starting >>> }"; began[$name]=$SECONDS ;;
        'Finished <<< '*|'Failed <<< '*) name="${line#* <<< }"; unset "began[${name%% *}]" ;;
        'Summary'*) ;;
        *) continue ;;
      esac
      echo "   $line" | cut -c1-100
      last=$SECONDS
    elif [ "$status" -gt 128 ]; then   # no line for $tick s
      now=$SECONDS
      if [ $((now - last)) -ge "$tick" ] && [ ${#began[@]} -gt 0 ]; then
        local running=()
        for name in "${!began[@]}"; do running+=("$name ($((now - began[$name])) s)"); done
        echo "   ... still building: ${running[*]}"
        last=$now
      fi
    else
      break   # end of colcon's output
    fi
  done
}

# shellcheck disable=SC1091
source .venv/bin/activate
env AMENT_PREFIX_PATH="$VIRTUAL_ENV" PYTHONUNBUFFERED=1 colcon --log-base build/colcon-log \
    build --symlink-install --event-handlers console_cohesion- --base-paths src \
    2>&1 | tee build/colcon.out | progress
code=${PIPESTATUS[0]}
if [ "$code" -ne 0 ]; then
  cat build/colcon.out
  echo "   the build failed (exit $code): its output is above and in build/colcon.out" >&2
  exit 1
fi
echo "$sum" > "$stamp"
echo "   built: $(ls -d install/*/ | wc -l) packages in install/; use them in a shell with: source scripts/env.sh"
