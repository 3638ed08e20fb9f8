"""Code generation: knows expressions, not spacecraft.

- :mod:`.spec` describes what to emit in plain SymPy: a
  :class:`~.spec.FunctionSpec` (inputs, outputs, guards), a
  :class:`~.spec.StatefulSpec` (parameters, state, init and step blocks,
  saturation), the math functions a spec may call;
- :mod:`.cse` does the common-subexpression elimination every backend prints;
- :mod:`.c_backend` and :mod:`.casadi_backend` are the two backends, each
  with its configuration dataclass, its printer and its renderer (specs to
  view dataclasses); their templates (``templates/c``, ``templates/casadi``,
  with shared ``macros.j2``) hold the syntax;
- :mod:`.render` is the jinja2 environment and writes the files.

Nothing outside these modules and the templates writes C or CasADi code.
"""
