"""Symbolic derivation and code generation for the attitude control of a pitch
bias-momentum satellite ("Attitude Control of a Bias Momentum Satellite Using Moment of
Inertia", IEEE TAES 38(1), 2002).

Three layers, the data flowing one way:

* :mod:`derive.model` -- the symbolic model, in the paper's order: symbols ->
  rigid body and wheel (1)-(2) -> kinematics (7) -> Euler's equation (3)-(6)
  -> linearization (8)-(13) -> transfer polynomials (14)-(24) -> closed loops
  (31), (41) and the combined law; the validity rules; exact stability;
* :mod:`derive.emit` and :mod:`derive.codegen` -- what is emitted (function
  specs, the flight controller, the report) and the spacecraft-free code
  generator that prints it to C and CasADi -> ``generated/``;
* :mod:`derive.analysis` -- the numeric design tools (analyze, tune,
  simulate, interop, figures), which call the generated functions.
"""
