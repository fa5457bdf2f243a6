# Software of every rule. The README's set-up installs the same packages with pip into a
# virtual environment (pyproject.toml); this file lets `--software-deployment-method conda`
# rebuild it elsewhere.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - "lammps[mpi]>=2025.7.22,<2026"
      - "mpi4py>=4.0,<5"
      - "numpy>=1.26,<3"
      - "scipy>=1.11,<2"
      - "xarray>=2024.1"
      - "netCDF4>=1.6,<2"
      - "matplotlib>=3.8,<4"
      - "pyyaml>=6"
      - -e ../..
