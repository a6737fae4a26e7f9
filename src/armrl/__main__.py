"""``python -m armrl``: the same as the ``armrl`` command."""

from armrl.cli import main

main()
