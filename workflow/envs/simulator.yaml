# The software of every rule (the same pins as environment.txt); used with --sdm conda.
name: plantdev
channels: [conda-forge]
dependencies:
  - python=3.11
  - pip
  - pip:
      - numpy==2.4.6
      - scipy==1.17.1
      - nlopt==2.11.0
      - pandas==3.1.1
      - pyarrow==26.0.1
      - matplotlib==3.11.2
      - seaborn==0.13.2
      - snakemake==9.27.1
      - PyYAML==6.0.3
      - jsonschema==4.26.0
      - pytest==9.0.3
      - hypothesis==6.155.2
      - tqdm==4.70.1
      - numba==0.68.1
      - meshio==5.3.5
