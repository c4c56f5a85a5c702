#!/usr/bin/env bash
# Creates (or updates) the Python virtual environment `.venv` at the repo root with every
# oracle library the scripts in tests/oracles/ and benches/compare/ use:
#   - the packages in tests/oracles/requirements.txt (libigl, pymeshlab, trimesh, numpy, ...)
#   - OpenMesh, which has no wheel and needs CMake < 4 to build: it is built once with
#     `--no-build-isolation` and the wheel is cached under
#     ${XDG_CACHE_HOME:-$HOME/.cache}/meshlam-wheels so later runs skip the ~90 s build.
# Idempotent: a second run only checks the imports (a stamp file records the hash of
# requirements.txt). Usage: tests/oracles/setup_venv.sh   (env: PYTHON, MESHLAM_VENV)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${MESHLAM_VENV:-$root/.venv}"
req="$here/requirements.txt"
cache="${XDG_CACHE_HOME:-$HOME/.cache}/meshlam-wheels"
openmesh_version="1.2.1"

# Pick the interpreter: PYTHON if given, else python3.11, else python3.
python="${PYTHON:-}"
if [[ -z "$python" ]]; then
    if command -v python3.11 >/dev/null 2>&1; then python=python3.11; else python=python3; fi
fi

t0=$SECONDS
# As root with apt (CI on a fresh Debian machine), installs a missing Debian package.
apt_install() {
    if [[ "$(id -u)" == 0 ]] && command -v apt-get >/dev/null 2>&1; then
        echo "setup_venv: apt-get install $*"
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"
    else
        return 1
    fi
}

if [[ ! -x "$venv/bin/python" ]]; then
    echo "setup_venv: creating $venv with $("$python" --version 2>&1)"
    # Debian's own python3 needs the python3-venv package for `-m venv` (ensurepip).
    if ! "$python" -m venv "$venv"; then
        rm -rf "$venv"
        pyver="$("$python" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
        apt_install "python$pyver-venv" || apt_install python3-venv
        "$python" -m venv "$venv"
    fi
fi
py="$venv/bin/python"
# The openmesh build calls `cmake` from PATH: put the venv's (CMake < 4) first.
export PATH="$venv/bin:$PATH"
pip=("$py" -m pip --disable-pip-version-check)

# 1. Requirements (skipped when the stamp matches the current requirements.txt).
stamp="$venv/.meshlam-requirements.sha256"
want="$(sha256sum "$req" | cut -d' ' -f1)"
if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
    echo "setup_venv: installing $req"
    "${pip[@]}" install --quiet -r "$req"
    echo "$want" >"$stamp"
else
    echo "setup_venv: requirements up to date"
fi
echo "setup_venv: requirements done after $((SECONDS - t0)) s"

# 2. OpenMesh: install from the cached wheel, building it first if there is none.
if ! "$py" -c "import openmesh" >/dev/null 2>&1; then
    mkdir -p "$cache"
    pytag="$("$py" -c 'import sys; print(f"cp{sys.version_info[0]}{sys.version_info[1]}")')"
    wheel="$(ls "$cache"/openmesh-"$openmesh_version"-"$pytag"-*.whl 2>/dev/null | head -n 1 || true)"
    if [[ -z "$wheel" ]]; then
        echo "setup_venv: building openmesh $openmesh_version from source (about 90 s)"
        if ! command -v c++ >/dev/null 2>&1; then
            apt_install g++ make || { echo "setup_venv: the openmesh build needs a C++ compiler" >&2; exit 1; }
        fi
        tb=$SECONDS
        # The sdist's CMakeLists needs CMake < 4; build without isolation so this CMake is used.
        "${pip[@]}" install --quiet "cmake<4" setuptools wheel setuptools_scm
        tmp="$(mktemp -d)"
        "${pip[@]}" wheel --quiet --no-build-isolation --no-deps -w "$tmp" "openmesh==$openmesh_version"
        built="$(ls "$tmp"/openmesh-*.whl | head -n 1)"
        cp "$built" "$cache/"
        rm -rf "$tmp"
        wheel="$cache/$(basename "$built")"
        echo "setup_venv: built $(basename "$wheel") in $((SECONDS - tb)) s"
    else
        echo "setup_venv: using cached $(basename "$wheel")"
    fi
    "${pip[@]}" install --quiet --no-deps "$wheel"
fi

# 3. Check that every oracle imports here (pymeshlab's wheel needs glibc >= 2.35).
"$py" - <<'PY'
import importlib
import importlib.metadata
for module, dist in [("numpy", "numpy"), ("scipy", "scipy"), ("igl", "libigl"), ("pymeshlab", "pymeshlab"),
                     ("trimesh", "trimesh"), ("openmesh", "openmesh"), ("safetensors", "safetensors"),
                     ("ml_dtypes", "ml_dtypes"), ("jax", "jax")]:
    importlib.import_module(module)
    print(f"setup_venv: {dist} {importlib.metadata.version(dist)} imports")
import numpy as np
import pymeshlab
# Loads the plugins and runs a filter: fails on a too-old glibc (the wheel needs >= 2.35).
ms = pymeshlab.MeshSet()
ms.add_mesh(pymeshlab.Mesh(np.eye(3), np.array([[0, 1, 2]], dtype=np.int32)))
assert ms.get_topological_measures()["faces_number"] == 1
PY
echo "setup_venv: done in $((SECONDS - t0)) s ($venv)"
