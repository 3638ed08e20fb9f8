"""Named output lengths and the struct-argument variants of the C library
(beyond the paper).

* Every output array of a model function's prototype is sized by a named
  constant of the header, whose value is the length of the same output of
  the generated CasADi function (an independent backend).
* Every model function with three or more scalar inputs has a variant
  ``<name>_s`` taking them as the fields of one structure; it returns the
  same code and the same outputs as the scalar function, for valid and for
  refused inputs, and BM_ERR_NULL (outputs zeroed) for a NULL structure.
"""
import ctypes
import numpy as np
import pytest

from support import cbuild, cheader

_SCALARS, _VECTORS = cheader.VALID_SCALARS, cheader.VALID_VECTORS
_defines, _prototypes, _size = cheader.defines, cheader.prototypes, cheader.length


def test_output_lengths_are_named_constants(cm):
    defines = _defines()
    for name, params in _prototypes().items():
        if name.startswith("bm_ctrl") or name.endswith("_s"):
            continue
        fn = getattr(cm, name[len("bm_"):])
        outs = [p for p in params if not p[0] and p[3] is not None]
        assert len(outs) == fn.n_out(), name
        for i, (_, _, pname, size) in enumerate(outs):
            assert all(not f.strip().isdigit() for f in size.split("*")), \
                f"{name}: {pname}[{size}] has a literal length"
            assert _size(size, defines) == fn.numel_out(i), f"{name}: {pname}[{size}]"


def test_the_named_lengths_of_the_polynomials(cm):
    defines = _defines()
    for macro, fn, i in (("BM_NC_PD", "charpoly_pd", 0), ("BM_NC_NUT", "charpoly_nutation", 0),
                         ("BM_NC_COMB", "charpoly_combined", 0),
                         ("BM_NC_COMB", "charpoly_combined_full", 0),
                         ("BM_NC_DELTA", "transfer_polynomials", 0),
                         ("BM_NC_A", "transfer_polynomials", 1),
                         ("BM_NC_B", "transfer_polynomials", 2),
                         ("BM_NC_GAMMA", "transfer_polynomials", 3)):
        assert defines[macro] == getattr(cm, fn).numel_out(i), macro


def _args_struct(name):
    fields = cbuild.header_struct_fields(f"{name}_args")
    return fields, type(f"{name}_args", (ctypes.Structure,),
                        {"_fields_": [(f, ctypes.c_double) for f in fields]})


def test_every_function_with_many_scalars_has_a_struct_variant():
    protos = _prototypes()
    model = {n: p for n, p in protos.items() if not n.startswith("bm_ctrl") and not n.endswith("_s")}
    many = {n for n, p in model.items() if sum(1 for q in p if q[3] is None) >= 3}
    assert many >= {"bm_charpoly_pd", "bm_charpoly_nutation", "bm_charpoly_combined"}
    assert {n[:-2] for n in protos if n.endswith("_s")} == many
    fields, _ = _args_struct("bm_charpoly_nutation")
    assert fields == ["h", "eta", "kp", "kd", "knut", "tau1", "tau2"]


@pytest.mark.slow
@pytest.mark.parametrize("change", [{}, {"kp": 1e300}, {"eta": float("nan")}, {"tau1": -1.0}])
def test_struct_variant_equals_the_scalar_function(clib, change):
    protos = _prototypes()
    variants = [n[:-2] for n in protos if n.endswith("_s")]
    assert variants, "no struct-argument variant in the header"
    for name in variants:
        scalars = dict(_SCALARS, **change)
        fields, S = _args_struct(name)
        struct = S(*[scalars[f] for f in fields])
        rc, out = _scalar_call(clib.lib, name, protos[name], scalars)
        rc_s, out_s = _scalar_call(clib.lib, name + "_s", protos[name + "_s"], scalars, struct)
        refused = any(k in fields for k in change)
        assert rc == rc_s and (rc == 0) == (not refused), f"{name}: {rc} vs {rc_s}"
        for a, b in zip(out, out_s):
            assert np.array_equal(a, b), name
        rc_n, out_n = _scalar_call(clib.lib, name + "_s", protos[name + "_s"], scalars,
                                   null=True)
        assert rc_n == cbuild.BM_ERR_NULL and all(not o.any() for o in out_n), name


def _scalar_call(lib, name, params, scalars, struct=None, null=False):
    """Call ``name``: vectors from _VECTORS, scalars from ``scalars``, the
    structure ``struct`` (or NULL); returns (rc, outputs)."""
    defines = _defines()
    args, outs, keep = [], [], []
    for const, typ, pname, size in params:
        if typ.endswith("*"):
            args.append(None if null else ctypes.byref(struct))
        elif size is None:
            args.append(ctypes.c_double(scalars[pname]))
        else:
            n = _size(size, defines)
            a = np.ascontiguousarray(_VECTORS[pname] if const else np.full(n, 7.0), dtype=float)
            keep.append(a)
            if not const:
                outs.append(a)
            args.append(a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    fn = getattr(lib, name)
    fn.restype = ctypes.c_int
    return fn(*args), outs
