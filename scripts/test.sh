#!/usr/bin/env bash
# The test suite, on a fresh Debian or Ubuntu machine with the Rust toolchain,
# gcc and Python: installs what the tests need where it is missing (saying
# what), then runs the Rust tests of every crate and the Python package's.
#   - Mesa's software Vulkan device (mesa-vulkan-drivers, libvulkan1): the GPU
#     tests run on it where the machine has no GPU;
#   - Chromium: the report tests open pages in it headless (or set
#     TALUS_CHROMIUM to a browser of your own, and nothing is installed);
#   - the Python package (maturin builds it, numpy from PyPI) with pytest,
#     dask and matplotlib, by pip.
# Extra arguments go to `cargo test` (e.g. `scripts/test.sh -- --ignored`
# for the slow tests).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=()
ls /usr/share/vulkan/icd.d/lvp_icd.* >/dev/null 2>&1 || packages+=(mesa-vulkan-drivers libvulkan1)
if [ -z "${TALUS_CHROMIUM:-}" ] && [ ! -x /usr/bin/chromium ]; then
    packages+=(chromium)
fi
if [ ${#packages[@]} -gt 0 ]; then
    echo "scripts/test.sh: installing ${packages[*]} (apt)" >&2
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends \
        "${packages[@]}" >/dev/null
fi

cargo test --release "$@"
echo "scripts/test.sh: installing the Python package and its test tools (pip)" >&2
python3 -m pip install --quiet "./python[test]" matplotlib
TALUS_BIN="$PWD/target/release/talus" python3 -m pytest -q python/tests
