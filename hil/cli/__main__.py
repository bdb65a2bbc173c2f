"""``python -m hil.cli`` is the ``hil`` command.

Guarded: worker processes started with ``spawn`` (``hil sweep``) import this
module as ``__mp_main__`` and must not run the command again.
"""

import sys

from hil.cli import main

if __name__ == "__main__":
    sys.exit(main())
