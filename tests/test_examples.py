"""The Examples sections of the public entry points run and give what they show (doctest):
the continuum predictor (:func:`analysis.continuum.predict`, :func:`analysis.continuum.evolve`)
and the fits of c and b (:func:`analysis.fits.drag.fit_inclination`,
:func:`analysis.fits.diffusivity_fit.fit_diffusivity_slope`)."""

import doctest
import importlib

import pytest

ENTRY_POINTS = {
    "analysis.continuum._predict": "predict",
    "analysis.continuum._evolve": "evolve",
    "analysis.fits.drag": "fit_inclination",
    "analysis.fits.diffusivity_fit": "fit_diffusivity_slope",
    "analysis.fields.ordering": "layering_amplitude",
    "analysis.fields.correlation": "correlated_mean",
}


@pytest.mark.parametrize("module_name, function", ENTRY_POINTS.items())
def test_examples_run(module_name, function):
    module = importlib.import_module(module_name)
    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(module) if t.name.endswith(f".{function}")]
    assert tests and tests[0].examples, f"{module_name}.{function} has no Examples section"
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0 and result.attempted >= 2
