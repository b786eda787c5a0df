#!/bin/bash
# A font for labelled plots (`run --plot`). The tests pass without one: the plot is then drawn
# without any text. Idempotent; never fails CI.
set -u
if [ ! -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ]; then
    (export DEBIAN_FRONTEND=noninteractive; apt-get install -y -qq fonts-dejavu-core >/dev/null 2>&1) \
        || echo "notice: fonts-dejavu-core could not be installed; plots are drawn without text"
fi
exit 0
