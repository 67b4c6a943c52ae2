"""``python -m linkage_rs ...``: the ``linkage`` command line, run through the extension.

The same parser, subcommands, flags, output and exit codes as the ``linkage`` binary (degrees and the
design file's lengths at this edge): 0 done, 1 a model's "no" or a failure, 2 a bad argument.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence

from ._linkage_rs import run_cli


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``linkage`` with ``argv`` (default: this process's arguments) and return its exit code.

    Meant for a process of its own (``python -m``): a long command (``optimize``, ``pareto``) stopped by a
    signal ends the process with 128 + the signal's number, and after one has run, Ctrl-C ends the process
    instead of raising ``KeyboardInterrupt``.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    # The command writes to the process's own stdout and stderr, after whatever Python has buffered.
    sys.stdout.flush()
    sys.stderr.flush()
    return run_cli(["python -m linkage_rs", *args])


if __name__ == "__main__":
    # As a command-line tool: end quietly when the reader of a pipe goes away (`... | head`), as the binary does.
    if hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    sys.exit(main())
