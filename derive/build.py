"""``make derive``: run the pipeline and write everything under ``generated/``."""
import sys
from pathlib import Path

from . import emit, pipeline, report
from .codegen import render

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"


def build(out_dir=GENERATED, stream=None, quiet=False):
    """Derive, emit C and CasADi, and write the report into ``out_dir``.

    Prints each stage with its wall time (to ``stream``, default stderr).
    Returns ``(derivation, written_paths, op_counts, stage_times)``.

    Writes everything derived from (1)-(41).
    """
    stream = stream or sys.stderr
    st = pipeline.Stages(stream=stream, quiet=quiet)
    if not quiet:
        shown = Path(out_dir).resolve()
        try:
            shown = shown.relative_to(Path.cwd())
        except ValueError:
            pass
        print(f"derive: writing {shown}/", file=stream)
    d = pipeline.run(st)
    env = render.environment()
    with st("emit"):
        written, ops = emit.emit(d, out_dir)
        written.append(render.write(Path(out_dir) / "__init__.py",
                                    env.get_template("casadi/__init__.py.j2").render(
                                        command=emit.COMMAND, model_hash=d.model_hash())))
    with st("report"):
        written.append(render.write(Path(out_dir) / "DERIVATION.md", report.render(d, env)))
    if not quiet:
        total = sum(st.times.values())
        print(f"  {'total':<18}{total:7.2f} s", file=stream)
        print(f"derive: {len(written)} files, model hash {d.model_hash()}", file=stream)
        for name, (c_ops, _) in ops.items():
            print(f"  ops after CSE  {name:<22}{c_ops:6d}", file=stream)
    return d, written, ops, dict(st.times)
