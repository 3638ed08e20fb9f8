"""Monte Carlo campaigns with the flight C in the loop (issue 21).

:mod:`~derive.campaign.spec` reads the ``[montecarlo]`` table,
:mod:`~derive.campaign.runs` flies one run, :mod:`~derive.campaign.engine`
runs many (local processes or a dask cluster, chunk by chunk),
:mod:`~derive.campaign.outputs` writes the table, summary and figures,
:mod:`~derive.campaign.cli` is ``python -m derive montecarlo``.
"""
