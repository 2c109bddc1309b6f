#!/usr/bin/env bash
# Build and install the project's interface packages (src/<package>, CMake) into a virtual
# environment, with no system ROS: the ros-jazzy-* build wheels provide ament_cmake and the rosidl
# generators. Packages are built in the order given (a later one may use an earlier one).
#   usage: tools/build_msgs.sh VENV PACKAGE...
set -euo pipefail
venv=$(cd "${1:?usage: $0 VENV PACKAGE...}" && pwd)
shift
[ $# -gt 0 ] || { echo "usage: $0 VENV PACKAGE..." >&2; exit 2; }
repo=$(cd "$(dirname "$0")/.." && pwd)
python="$venv/bin/python"

# The wheels' exported cmake files name the wheel build machine's Python and numpy include
# directories; cmake's generate step fails until they name this venv's.
"$python" "$repo/tools/patch_cmake_includes.py" "$venv"
export CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH"

build_package() {
    local package=$1 build="$repo/build/$1"
    rm -rf "$build"
    mkdir -p "$build"
    cmake -S "$repo/src/$package" -B "$build" \
        -DCMAKE_INSTALL_PREFIX="$venv" \
        -DPython3_EXECUTABLE="$python" \
        -DBUILD_TESTING=OFF > "$build/configure.log" 2>&1 \
        || { tail -n 40 "$build/configure.log"; echo "$package: cmake configure failed" >&2; exit 1; }
    cmake --build "$build" -j "$(nproc)" > "$build/build.log" 2>&1 \
        || { tail -n 40 "$build/build.log"; echo "$package: build failed" >&2; exit 1; }
    cmake --install "$build" > "$build/install.log" 2>&1 \
        || { tail -n 40 "$build/install.log"; echo "$package: install failed" >&2; exit 1; }
    "$python" -c "import $package.msg" \
        || { echo "$package: built but does not import from $python" >&2; exit 1; }
    echo "$package: built and installed into $venv"
}

for package in "$@"; do
    build_package "$package"
done
