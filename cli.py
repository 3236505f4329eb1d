#!/usr/bin/env python3
"""Thin shim: ``python cli.py ARGS`` is ``symne ARGS``."""

import sys

try:
    from symne.cli import main
except ImportError as exc:  # run from a clone before installing: say so in one line, not a traceback
    missing = getattr(exc, "name", None) or exc
    sys.stderr.write(
        f"Error: symne's dependencies are not installed here (no module {missing!r}); install first: "
        "python3 -m venv .venv && .venv/bin/pip install -e . (the README's set-up), "
        "then run .venv/bin/python cli.py\n"
    )
    sys.exit(2)

if __name__ == "__main__":
    sys.exit(main())
