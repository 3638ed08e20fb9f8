"""Code generation: knows expressions, not spacecraft.

:mod:`.spec` describes a function (inputs, outputs, guards) in plain SymPy;
:mod:`.printers` does CSE and prints C99 and CasADi; :mod:`.render` fills the
jinja2 templates in ``templates/`` and writes the files.
"""
