#!/usr/bin/env bash
# Set up this clone's environment in two layers (called by `make setup`):
#   1. the dependencies (requirements.lock) in a venv shared by every clone on this machine,
#      keyed by the lock file's hash and built once (~5 min): SHARED;
#   2. a thin venv of this clone's own (VENV, seconds): it reads SHARED's site-packages through a
#      .pth file, holds this clone's editable install and its own copies of SHARED's console
#      scripts, so `copolicy`, `dvc` and `pytest` always run this clone's code. A project installed
#      into the shared venv itself would run whichever clone installed it last.
# Usage: scripts/clone_venv.sh PYTHON SHARED VENV
set -euo pipefail
python=$1 shared=$2 venv=$3
site=lib/python3.11/site-packages

if [ ! -f "$shared/.complete" ]; then
  echo "setup: building the shared environment $shared (once per lock file, ~5 min)"
  rm -rf "$shared"
  mkdir -p "$(dirname "$shared")"
  "$python" -m venv "$shared"
  "$shared/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.lock
  touch "$shared/.complete"
fi
# An older layout installed the project into the shared venv: take it out, so no clone imports another's code.
if compgen -G "$shared/$site/copolicy-*.dist-info" >/dev/null; then
  "$shared/bin/python" -m pip uninstall --quiet --disable-pip-version-check -y copolicy
fi

rm -rf "$venv"
"$python" -m venv --without-pip "$venv"
here=$(cd "$venv" && pwd)
# Processed after the clone's own .pth files (names sort after "__editable__"), so this clone's finder comes first.
echo "import site; site.addsitedir('$shared/$site')" > "$here/$site/zz_copolicy_shared_deps.pth"
for script in "$shared"/bin/*; do
  name=$(basename "$script")
  case $name in python* | pip* | activate* | Activate.ps1 | copolicy) continue ;; esac
  if head -n1 "$script" | grep -q "^#!$shared/bin/python"; then
    { echo "#!$here/bin/python"; tail -n +2 "$script"; } > "$here/bin/$name"
    chmod +x "$here/bin/$name"
  else
    ln -s "$script" "$here/bin/$name"
  fi
done
"$here/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
"$here/bin/python" -m pip check
