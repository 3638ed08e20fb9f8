"""Monte Carlo campaigns with the flight C in the loop (beyond the paper).

:mod:`~derive.campaign.spec` reads the ``[montecarlo]`` table,
:mod:`~derive.campaign.runs` flies one run (the emitted ``bm_dynamics_full``
and the flight controller compiled together), :mod:`~derive.campaign.engine`
runs many (in this process, a local process pool or a dask cluster, chunk
by chunk), :mod:`~derive.campaign.outputs` writes the table, summary and
figures, :mod:`~derive.campaign.cli` is ``python -m derive montecarlo``.
"""
