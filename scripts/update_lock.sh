#!/usr/bin/env bash
# Regenerate requirements.lock from the current .venv: every distribution pip installed, pinned.
# (pip freeze would also list the ROS message packages that the ros-jazzy-* wheels carry as
# egg-info inside them; they are not on PyPI, so only pip-installed dists are kept.)
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python - <<'PY' > requirements.lock
import importlib.metadata as md, pathlib
rows = set()
for d in md.distributions():
    p = pathlib.Path(d._path)
    if (p / 'INSTALLER').exists() and (p / 'INSTALLER').read_text().strip() == 'pip':
        if (p / 'direct_url.json').exists():
            continue                      # editable / local installs
        rows.add(f"{d.metadata['Name']}=={d.version}")
print('\n'.join(sorted(rows, key=str.lower)))
PY
echo "requirements.lock: $(wc -l < requirements.lock) pinned distributions"
