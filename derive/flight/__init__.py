"""The generated flight C called from Python: one build helper
(:mod:`derive.flight.build`: ``generated/c`` compiled with the strict flags
of ``derive/codegen/cflags.txt``) and one ctypes wrapper
(:mod:`derive.flight.clib`, its structures read from the generated header
by :mod:`derive.codegen.c_header`, the C backend's reader of what it
writes). The tests, ``make validate`` and the
overflow checks of ``make prove`` call the C through these."""
