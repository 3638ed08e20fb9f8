"""The strict C flags of the generated library: one home, ``cflags.txt``
beside this module (one flag a line, ``#`` lines are comments). The
Makefile (``make c-example``), the tests' builds, ``make bench`` and ``make
target`` read it; a flight build that embeds ``generated/c`` can too (it
ships with the package)."""
from pathlib import Path

#: The flags file.
FILE = Path(__file__).resolve().with_name("cflags.txt")


def read(path=FILE):
    """The flags of ``path`` (default :data:`FILE`) as a list of strings."""
    flags = []
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            flags.extend(line.split())
    return flags


__all__ = ["FILE", "read"]
