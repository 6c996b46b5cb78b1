#!/usr/bin/env bash
# Rewrites each tool's --help block in README.md (between <!-- help:TOOL --> and <!-- /help -->)
# from the built binary, so the README and --help cannot drift; tests/test_tools checks they agree.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${MMM_BIN:-build/release/tools}
python3 - "$bin" <<'PY'
import re, subprocess, sys
bin = sys.argv[1]
text = open("README.md").read()
def repl(m):
    # "help:TOOL" or "help:TOOL SUBCOMMAND"
    words = m.group(1).split()
    out = subprocess.run([f"{bin}/{words[0]}", *words[1:], "--help"], capture_output=True, text=True, check=True).stdout
    return f"<!-- help:{m.group(1)} -->\n```\n{out}```\n<!-- /help -->"
text = re.sub(r"<!-- help:([\w -]+?) -->.*?<!-- /help -->", repl, text, flags=re.S)
open("README.md", "w").write(text)
PY
