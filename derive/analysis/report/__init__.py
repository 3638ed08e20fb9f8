"""What the user reads: ``analyze`` (analyze), the pointing section (pointing), the
margins section (margins_section), the figures and their CSV (figures, figures_pointing,
figures_margins, figure_files)."""
