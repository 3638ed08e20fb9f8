"""Symbolic derivation and code generation for the attitude control of a pitch
bias-momentum satellite ("Attitude Control of a Bias Momentum Satellite Using Moment of
Inertia", IEEE TAES 38(1), 2002).

The pipeline, in the paper's order: :mod:`symbols` -> :mod:`model` ->
:mod:`kinematics` -> :mod:`euler` -> :mod:`linearize` -> :mod:`transfer` ->
:mod:`closed_loop` -> :mod:`codegen` -> ``generated/``.
"""
