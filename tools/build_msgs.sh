#!/usr/bin/env bash
# Build and install the quad_msgs interface package into a virtual environment, with no system
# ROS: the ros-jazzy-* build wheels provide ament_cmake and the rosidl generators.
#   usage: tools/build_msgs.sh VENV
set -euo pipefail
venv=$(cd "${1:?usage: $0 VENV}" && pwd)
repo=$(cd "$(dirname "$0")/.." && pwd)
python="$venv/bin/python"
build="$repo/build/quad_msgs"

# The wheels' exported cmake files name the wheel build machine's Python and numpy include
# directories; cmake's generate step fails until they name this venv's.
"$python" "$repo/tools/patch_cmake_includes.py" "$venv"

rm -rf "$build"
mkdir -p "$build"
export CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH"
cmake -S "$repo/src/quad_msgs" -B "$build" \
    -DCMAKE_INSTALL_PREFIX="$venv" \
    -DPython3_EXECUTABLE="$python" \
    -DBUILD_TESTING=OFF > "$build/configure.log" 2>&1 \
    || { tail -n 40 "$build/configure.log"; echo "quad_msgs: cmake configure failed" >&2; exit 1; }
cmake --build "$build" -j "$(nproc)" > "$build/build.log" 2>&1 \
    || { tail -n 40 "$build/build.log"; echo "quad_msgs: build failed" >&2; exit 1; }
cmake --install "$build" > "$build/install.log" 2>&1 \
    || { tail -n 40 "$build/install.log"; echo "quad_msgs: install failed" >&2; exit 1; }
"$python" -c "import quad_msgs.msg" \
    || { echo "quad_msgs: built but does not import from $python" >&2; exit 1; }
echo "quad_msgs: built and installed into $venv"
