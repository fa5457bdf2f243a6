"""The report of the campaign: the paper's numbers, the headline verdicts, HTML and figures.

Modules (this package imports none of them, so that ``analysis.report.paper`` can be used by
low-level modules without pulling in plotting):

* :mod:`.paper`       every number the paper states that the campaign uses, with its place;
* :mod:`.formatting`  the one formatter of a value ± its error;
* :mod:`.headline`    the paper's numbers beside the measured ones, with a verdict;
* :mod:`.html`        the HTML pages and tables of the report;
* :mod:`.sweeps`      the mixture cases grouped into the scene's sweeps;
* :mod:`.figures`     the figures, one module per stage (matplotlib).
"""
