"""Stage 2 of the pipeline: the time-averaged per-bin fields of a DEM case (§2, §4).

* :mod:`.profiles`        the fields of one case (φ, v_x, γ̇, T, D, stresses) from block means;
* :mod:`.msd`             mean square displacement in y by starting bin (fig 7);
* :mod:`.block_average`   block means and their errors for correlated time series;
* :mod:`.steady_state`    when a flow is steady (kinetic energy, f(y), Δy) and the bracket test;
* :mod:`.bulk_region`     the bins away from the base and the free surface (§4.2);
* :mod:`.ordering`        whether a layer has ordered into planes (issue 20: never certified);
* :mod:`.finished_cases`  the finished cases read by every fit, and their shared settings.

The DEM driver (:mod:`analysis.dem`) accumulates these fields while it runs; everything here
works on numpy and xarray alone.
"""
