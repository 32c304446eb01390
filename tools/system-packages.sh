# Sourced by tools/test and tools/leak-check: installs a Debian package only when its
# command is missing, and only where a system package is unavoidable (gcc, valgrind,
# chromium). As root it runs apt-get; otherwise sudo (asked once, up front, with the
# reason); without either it stops and names the command to run.
# Everything else the tests need is installed without privileges: Python packages in
# target/venv, cargo-fuzz under target/cargo-tools, libclang from PyPI.

# need_system_package COMMAND REASON PACKAGE...
need_system_package() {
    local command=$1 reason=$2
    shift 2
    command -v "$command" >/dev/null 2>&1 && return 0
    local apt=(apt-get)
    if [ "$(id -u)" != 0 ]; then
        if command -v sudo >/dev/null 2>&1; then
            echo "== $reason needs the Debian package(s) $*: installing with sudo"
            apt=(sudo apt-get)
        else
            echo "error: $reason needs the Debian package(s) $*; install them (apt-get install $*) and run again" >&2
            exit 1
        fi
    else
        echo "== installing $* ($reason)"
    fi
    DEBIAN_FRONTEND=noninteractive "${apt[@]}" update -qq
    DEBIAN_FRONTEND=noninteractive "${apt[@]}" install -y -qq "$@" >/dev/null
}
