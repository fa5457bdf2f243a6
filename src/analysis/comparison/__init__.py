"""Stage 5 of the pipeline: the continuum model (:mod:`analysis.continuum`) against the DEM.

* :mod:`.steady`     the predicted steady profiles against each DEM mixture (§4.3, figs 15-17);
* :mod:`.flow_misses` what a disagreeing v_x, γ̇ or φ profile's miss is made of (base layer, bulk);
* :mod:`.transient`  the approach to the segregated state, Δy(t), against eq. (3.21).
"""
