"""Design search: the uncertainty box and its scoring (tune_box), the pointing objective
(tune_pointing), ``tune`` (tune), a gain search for any registered law (law_tune)."""
