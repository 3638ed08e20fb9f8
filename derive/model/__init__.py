"""The symbolic model, spacecraft-specific: symbols, the rigid body with its
pivoted wheel (1)-(2), kinematics (7), Euler's equation (3)-(6), the
linearization (8)-(13), the transfer polynomials (14)-(24), the closed loops
(31), (41) and the combined law, their discretisation, the validity rules,
exact stability and the paper's printed forms. :mod:`.pipeline` runs the
stages in the paper's order."""
