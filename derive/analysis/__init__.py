"""Design analysis on the derived model: the tool the paper's figures come from.

Modules
-------
config     spacecraft + design description (TOML), validation, bundled examples
types      typed data: Plant, Design (the one design column order), Uncertainty,
           SimSettings; Record, the base of the typed results
exact      the generated CasADi functions replayed in exact rational arithmetic
loops      closed-loop polynomials and poles from the generated CasADi functions
analyze    ``python -m derive analyze``: poles, damping, exact stability ranges
modes      mode names from eigenvectors (participation factors); the nutation frequency
locus      vectorized root loci (batched companion-matrix eigenvalues)
tune       ``python -m derive tune``: worst-case damping over an uncertainty box
simulate   nonlinear simulation of the closed loops (generated dynamics)
interop    python-control TransferFunction / StateSpace objects
figures    ``python -m derive figures``: the paper's Figs. 2, 4-8 and the tuned design
cli        the subcommands ``analyze``, ``tune``, ``figures``

Data flows one way: this package reads :mod:`derive` and :mod:`generated`;
nothing there imports it.
"""
