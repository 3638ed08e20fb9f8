"""Helpers shared by the tests: one C-build helper (:mod:`.cbuild`, whose
strict flags come from ``derive/codegen/cflags.txt``, the list the Makefile and the
benchmarks read too), one ctypes wrapper of the generated library
(:mod:`.clib`), and independent constructions used as test truth
(:mod:`.physical`, :mod:`.spec_forms`)."""
