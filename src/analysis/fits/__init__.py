"""Stage 3 of the pipeline: the coefficients fitted to the finished cases (§4).

* :mod:`.buoyancy`               F_b/cosθ on the base flows (eq. 3.25, tables 3-4);
* :mod:`.drag`                   the Stokes-law coefficient c from heavy tracers (figs 4-5);
* :mod:`.diffusivity_fit`        the slope b of D = b γ̇ (fig 12);
* :mod:`.effective_temperature`  T_E and T_K of the mixtures (figs 9, 11);
* :mod:`.segregation_check`      the segregation model with measured T_E (figs 13-14);
* :mod:`.coefficients`           the fitted b and c of a scene (coefficients.json);
* :mod:`.regression`             weighted least squares with per-point errors;
* :mod:`.resampling`             the delete-one-block jackknife of b and c;
* :mod:`.error_against_run_time` the statistical error of b and c against run time.
"""
