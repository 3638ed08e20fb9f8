"""What the user reads: ``analyze`` (analyze), the pointing section (pointing), the
figures and their CSV (figures, figures_pointing, figure_files)."""
