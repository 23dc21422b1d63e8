#!/usr/bin/env bash
# planted_violations.sh PYTHON CHECKER: a small tree that follows the arrows passes; the same tree
# with one forbidden arrow of each kind planted fails, naming every one of them.
set -euo pipefail
python="$1"; checker="$2"
tree=$(mktemp -d)
trap 'rm -rf "$tree"' EXIT
mkdir -p "$tree"/{estimator/src,wire/src,sim/src,scenes/src,hil/src,tools/tamar}
echo '#include "tamar/estimator/messages.hpp"' > "$tree/estimator/src/a.cpp"
echo '#include "tamar/estimator/messages.hpp"' > "$tree/wire/src/nmea.cpp"
printf '#include "tamar/wire/nmea.hpp"\n#include "tamar/config/reader.hpp"\n' > "$tree/sim/src/b.cpp"
printf '#include "tamar/sim/simulator.hpp"\n' > "$tree/scenes/src/c.cpp"
printf '#include "tamar/wire/siimu02.hpp"\n#include "tamar/estimator/messages.hpp"\n' > "$tree/hil/src/d.cpp"
printf '#include "tamar/hil/sources.hpp"\n#include "tamar/scenes/renderer.hpp"\n#include "tamar/sim/simulator.hpp"\n' > "$tree/tools/tamar/e.cpp"
printf 'tamar_add_library(NAME hil\n  SOURCES src/d.cpp\n  PUBLIC_DEPS tamar::estimator tamar::wire)\n' > "$tree/hil/CMakeLists.txt"

if ! "$python" "$checker" "$tree"; then
  echo "FAIL: a tree that follows the arrows was refused" >&2
  exit 1
fi

# One violation of each kind, and of each rule.
echo '#include "tamar/hil/sources.hpp"' >> "$tree/estimator/src/a.cpp"        # the estimator reaches out
echo '#include "tamar/scenes/renderer.hpp"' >> "$tree/sim/src/b.cpp"         # the simulator reaches the renderer
echo '#include "tamar/hil/serial_port.hpp"' >> "$tree/sim/src/b.cpp"         # ... and the drivers
echo '#include "tamar/sim/simulator.hpp"' >> "$tree/hil/src/d.cpp"           # the drivers reach the simulator
echo '#include "tamar/sim/sensors.hpp"' >> "$tree/wire/src/nmea.cpp"         # the codecs reach the simulator
printf 'target_link_libraries(tamar_hil PUBLIC tamar::scenes)\n' >> "$tree/hil/CMakeLists.txt"
printf 'target_compile_definitions(tamar_hil PRIVATE X="${CMAKE_SOURCE_DIR}/sim/data")\n' >> "$tree/hil/CMakeLists.txt"

set +e
out=$("$python" "$checker" "$tree" 2>&1)
rc=$?
set -e
echo "$out"
[ "$rc" -eq 1 ] || { echo "FAIL: planted violations: exit $rc, expected 1" >&2; exit 1; }
for want in "estimator/src/a.cpp:2: include: estimator -> hil" \
            "sim/src/b.cpp:3: include: sim -> scenes" \
            "sim/src/b.cpp:4: include: sim -> hil" \
            "hil/src/d.cpp:3: include: hil -> sim" \
            "wire/src/nmea.cpp:2: include: wire -> sim" \
            "hil/CMakeLists.txt:4: link: hil -> scenes" \
            "hil/CMakeLists.txt:5: path: hil -> sim"; do
  grep -qF "$want" <<<"$out" || { echo "FAIL: not reported: $want" >&2; exit 1; }
done
n=$(grep -c "forbidden arrow:" <<<"$out")
[ "$n" -eq 7 ] || { echo "FAIL: $n arrows reported, expected exactly the 7 planted" >&2; exit 1; }
echo "planted_violations: the clean tree passes; all 7 planted arrows are refused"
