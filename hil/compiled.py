"""The guard of a compiled build (``tools/compile``): compiled modules must match their source.

``tools/compile`` builds the tick's hot modules with mypyc next to their ``.py`` files, where Python
imports the extension in the source's place, and writes :data:`MANIFEST`: the SHA-256 of each
compiled module's source. :func:`check` (run when ``hil`` is imported) refuses a build whose source
has changed since, so an edited model never runs as its stale compiled self. Without a manifest
(the usual, pure-Python install) it does nothing. This module itself is never compiled.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: the build's record: ``{"modules": {path from the repository root: SHA-256 of its source}}``
MANIFEST = Path(__file__).resolve().parent / "compiled.json"


def source_digest(path: Path) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def stale(manifest: Path = MANIFEST, root: Path = ROOT) -> list[str]:
    """The compiled modules (paths from ``root``) whose source differs from the build's, or is gone."""
    if not manifest.exists():
        return []
    modules = json.loads(manifest.read_text())["modules"]
    return [rel for rel, digest in modules.items()
            if not (root / rel).exists() or source_digest(root / rel) != digest]


def check(manifest: Path = MANIFEST, root: Path = ROOT) -> None:
    """Raise ``ImportError`` naming the changed sources if a compiled build is out of date."""
    changed = stale(manifest, root)
    if changed:
        more = f" and {len(changed) - 3} more" if len(changed) > 3 else ""
        raise ImportError(f"compiled modules are older than their source ({', '.join(changed[:3])}{more}): "
                          "run tools/compile again, or tools/compile --clean for pure Python")
