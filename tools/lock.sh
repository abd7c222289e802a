#!/usr/bin/env bash
# Resolve requirements.in in a scratch venv and write the full pinned lock to requirements.txt.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
"$root/.venv/bin/python" -c 'import sys; print(sys.executable)' >/dev/null
"$(readlink -f "$root/.venv/bin/python")" -m venv "$tmp/venv"
"$tmp/venv/bin/pip" install --quiet -r "$root/requirements.in"
{
  echo "# Full resolved lock of requirements.in (CPython 3.12/3.11, x86_64). Regenerate: make lock"
  "$tmp/venv/bin/python" - <<'PY'
import importlib.metadata as md
rows = {f"{d.metadata['Name']}=={d.version}" for d in md.distributions()
        if getattr(d, "_path", None) is not None and d._path.suffix == ".dist-info"
        and d.metadata["Name"] != "pip"}
print("\n".join(sorted(rows, key=str.lower)))
PY
} > "$root/requirements.txt"
echo "lock: wrote requirements.txt"
