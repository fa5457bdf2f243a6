"""The foundation every stage builds on; imports nothing else of the package.

* :mod:`.paper`       every number of the paper the campaign compares against or builds on;
* :mod:`.formatting`  the one formatter of a value ± its error;
* :mod:`.contact`     the contact model of §2 (stiffness, restitution, friction, time step);
* :mod:`.variables`   the catalogue of output variables (units, long names; CF-1.8);
* :mod:`.netcdf`      the CF-1.8 global attributes and the atomic NetCDF write;
* :mod:`.files`       writing any output so that it is either complete or absent.
"""
