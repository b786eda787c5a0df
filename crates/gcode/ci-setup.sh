#!/bin/bash
# Installs what the gcode crate's tests can use beyond Rust itself: LinuxCNC's
# stand-alone interpreter `rs274` (Debian's linuxcnc-uspace 2.9), unpacked into
# /opt/linuxcnc-uspace for tests/oracle.rs (the differential oracle).
# Idempotent; runs as root; never fails CI: without network or the package the
# oracle test prints a skip notice instead.
set -u
DEST=/opt/linuxcnc-uspace

smoke() {
    local dir
    dir=$(mktemp -d)
    printf 'T1 P1 Z0.1 D0\n' > "$dir/t.tbl"
    printf 'g0 x1\nm2\n' > "$dir/t.ngc"
    # rs274 keeps its tool table in $HOME/.tool.mmap: give it its own HOME.
    (cd "$dir" && HOME="$dir" LD_LIBRARY_PATH="$DEST/usr/lib" "$DEST/usr/bin/rs274" -t t.tbl -g t.ngc) \
        2>/dev/null | grep -q 'STRAIGHT_TRAVERSE(1.0000'
    local ok=$?
    rm -rf "$dir"
    return $ok
}

if [ -x "$DEST/usr/bin/rs274" ] && smoke; then
    echo "gcode ci-setup: rs274 oracle already installed in $DEST"
    exit 0
fi

if (
    set -e
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq libboost-python1.74.0 >/dev/null
    work=$(mktemp -d)
    cd "$work"
    apt-get download linuxcnc-uspace >/dev/null 2>&1
    mkdir -p "$DEST"
    dpkg -x linuxcnc-uspace_*.deb "$DEST"
    cd /
    rm -rf "$work"
    smoke
); then
    echo "gcode ci-setup: rs274 oracle installed in $DEST"
else
    echo "gcode ci-setup: SKIP: could not install the rs274 oracle (linuxcnc-uspace, libboost-python1.74.0);" \
        "crates/gcode/tests/oracle.rs will skip the differential test"
fi
exit 0
