"""The fingerprint of the native kernels' C sources (``kernels/csrc``).

``setup.py`` compiles it into the extension (``sx_source_hash``), and
:mod:`sixdof_id.kernels.native` compares it with the sources beside it where they are
there (a checkout, an editable install): a library built from other sources (the C edited
or pulled since the last build) is refused rather than called with arguments it may not
take.  Standard library only (``setup.py`` loads this file by path, before numpy exists).
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def source_hash(folder) -> str:
    """sha256 over the names and bytes of the ``*.c`` and ``*.h`` files of ``folder``."""
    h = hashlib.sha256()
    for path in sorted(Path(folder).glob("*.[ch]")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()
