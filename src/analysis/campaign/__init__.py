"""The top of the package: from ``config.yaml`` to DEM cases, their cost, and publishing.

* :mod:`.config`         scenes and cases: the configuration slice of every DEM case;
* :mod:`.cost_estimate`  what a scene will cost before it is launched;
* :mod:`.publish`        a finished scene's small outputs copied into ``reference/``;
* :mod:`.cli`            ``python -m analysis.campaign estimate|case|publish``.
"""
