"""Design analysis on the derived model: the tools the paper's figures come from.

Sub-packages, each importing only those before it (``tests/test_import_layers.py``):

plant      the spacecraft and its environment: types (Plant, Design, Uncertainty, Record),
           config (the spacecraft files, bundled examples in ``data/``), environment, equilibrium
loops      closed loops from the generated functions: loops, locus, exact, interop, modes,
           pointing_tf, tilt, trim, margins (gain, phase, delay margins)
sim        simulate (the ideal or the sampled law), law_sim (any registered law), validate,
           plausibility (the warnings: an implausible orbit, sample time, wheel command)
design     tune_box (the uncertainty box), tune_pointing, tune, law_tune
report     analyze, pointing, margins_section, figures, figures_pointing, figures_margins,
           figure_files (PNG and CSV)

``cli`` (``python -m derive``) sits on top. Data flows one way: this package reads
:mod:`derive` and :mod:`generated`; nothing there imports it.
"""
