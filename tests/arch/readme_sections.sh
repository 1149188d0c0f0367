#!/usr/bin/env bash
# readme_sections.sh BIN_DIR README [--write]
# The README's generated sections (between <!-- BEGIN name --> and <!-- END name -->)
# must equal what the built tools print; --write regenerates them (./exotune readme).
set -euo pipefail
BIN="$1"; README="$2"; MODE="${3:-check}"
tmp="$(mktemp)"; trap 'rm -f "$tmp"' EXIT
python3 - "$README" "$tmp" "$BIN" "$(cd "$(dirname "$README")" && pwd)" <<'PY'
import re, subprocess, sys
readme, out, bindir = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(readme).read()
def repl(m):
    name = m.group(1)
    cmds = {"param-table": ["params"], "eval-table": ["evaluate"]}
    if name not in cmds:
        raise SystemExit(f"unknown generated section {name}")
    gen = subprocess.run([bindir + "/exotune-design"] + cmds[name], capture_output=True,
                         text=True, check=True).stdout
    if name == "eval-table":
        gen = "```\n" + gen.replace(sys.argv[4], "<repo>") + "```\n"
    return f"<!-- BEGIN {name} -->\n{gen}<!-- END {name} -->"
new = re.sub(r"<!-- BEGIN ([a-z-]+) -->\n.*?<!-- END \1 -->", repl, text, flags=re.S)
open(out, "w").write(new)
PY
if [ "$MODE" = "--write" ]; then cp "$tmp" "$README"; echo "regenerated $README"; exit 0; fi
if ! diff -u "$README" "$tmp"; then
  echo "README generated sections are stale: run ./exotune readme" >&2
  exit 1
fi
echo "README generated sections are current"
