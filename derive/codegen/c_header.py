"""What the generated header ``bias_momentum.h`` declares, read back by the
C backend that writes it: ``#define`` values, the error codes and the fields of its structures
(so a wrapper built from them fails when the header changes)."""
import re
from pathlib import Path

#: The generated C library of the checkout (or of the installed package).
GEN_C = Path(__file__).resolve().parents[2] / "generated" / "c"


def text(gen_c=GEN_C):
    """The header's text."""
    return (Path(gen_c) / "bias_momentum.h").read_text()


def define(name, gen_c=GEN_C):
    """The integer value of ``#define name <digits>``.

    Raises
    ------
    LookupError
        When the header does not define ``name`` as an integer.
    """
    m = re.search(rf"^#define {name} (\d+)", text(gen_c), re.M)
    if not m:
        raise LookupError(f"{name} not defined in bias_momentum.h")
    return int(m.group(1))


def error_codes(gen_c=GEN_C):
    """The error-code macros (``BM_OK``, ``BM_ERR_*``) and their values."""
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"#define (BM_(?:OK|ERR_\w+)) \((-?\d+)\)", text(gen_c))}


def struct_fields(struct, gen_c=GEN_C):
    """Field names of ``typedef struct { bm_real ...; } struct;``, in order
    (an array field as ``name[SIZE]``).

    Raises
    ------
    LookupError
        When the structure is absent or has a field that is not ``bm_real``.
    """
    m = re.search(r"typedef struct \{([^{}]*)\}\s*" + struct + ";", text(gen_c))
    if not m:
        raise LookupError(f"{struct} not found in bias_momentum.h")
    body = re.sub(r"/\*.*?\*/", "", m.group(1), flags=re.S)
    fields = []
    for decl in filter(None, (d.strip() for d in body.split(";"))):
        m2 = re.match(r"bm_real\s+(.*)$", decl)
        if not m2:
            raise LookupError(f"unexpected field declaration {decl!r} in {struct}")
        fields += [item.strip() for item in m2.group(1).split(",")]
    return fields


def model_hash(gen_c=GEN_C):
    """The model hash the header states (``Model hash: ...``).

    Raises
    ------
    LookupError
        When the header states none.
    """
    m = re.search(r"Model hash: (\w+)", text(gen_c))
    if not m:
        raise LookupError("no model hash in bias_momentum.h")
    return m.group(1)


def field_comments(struct, gen_c=GEN_C):
    """``{field: (meaning, unit)}`` of ``struct`` from the comment of each
    ``bm_real name; /* meaning [unit] */`` line (unit ``""`` when none)."""
    m = re.search(r"typedef struct \{([^{}]*)\}\s*" + struct + ";", text(gen_c))
    if not m:
        raise LookupError(f"{struct} not found in bias_momentum.h")
    out = {}
    for f in re.finditer(r"bm_real\s+(\w+);\s*/\*\s*(.*?)\s*\*/", m.group(1)):
        doc = re.match(r"(.*?)\s*(?:\[([^\]]*)\])?$", f.group(2))
        out[f.group(1)] = (doc.group(1), doc.group(2) or "")
    return out
