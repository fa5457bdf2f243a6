"""Stage 6 of the pipeline: the report of the campaign (headline verdicts, HTML, figures).

* :mod:`.headline`   the paper's numbers beside the measured ones, with a verdict;
* :mod:`.html`       the HTML pages and tables of the report;
* :mod:`.sweeps`     the mixture cases grouped into the scene's sweeps;
* :mod:`.stability`  the figure and page of the numerical stability study;
* :mod:`.figures`    the figures, one module per stage (matplotlib).

The paper's numbers and the formatter live below, in :mod:`analysis.core`, so that the fits
use them without importing the report.
"""
