# Pipeline configuration: every run, grid and figure setting of `snakemake all`.
# config/README.md explains each key. Scene keys follow simulator/scene.py (DEFAULTS).
scene: paper              # name of this configuration; runs go to results/runs/<scene>/<params>/
seed: 1                   # base seed; replicate r of a grid point uses seed + r
replicates: 1             # noise replicates per grid point (curves show mean and spread if > 1)

base:                     # scene keys shared by every run (merged onto the simulator defaults)
  lattice: {rings: 10}
  primordium: {axial: [-3, 4]}
  stop: {area_total: 850.0, max_steps: 1500}
  output: {vertices_every: 10}

defaults:                 # values of the swept parameters where a grid does not set them
  kappa_f: 0.5
  kappa_s: 0.1
  eta: 0.0
  mu_b: 0.1
  lam: 0.0
  division: false

grids:
  rg_sweep:               # fig:growthRatioChange, fig:varyfkexponentialfit, Table S2 (eta = 0)
    kappa_s: 0.05
    kappa_f: [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95]
  eta_sweep:              # fig:feedbackGrowth, fig:feedbackROStress, fig:anisotropyScatterPlot, ...
    eta: [0.0, 1.0, 2.0, 4.0, 8.0, 16.0]
    rates:                # (kappa_f, kappa_s) named by Table S1's r_g
      rg4.8: [0.5, 0.1]
      rg9.4: [0.5, 0.05]
  equal_rg:               # fig:growthRationChangeComparision: both rates scaled x0.5 and x1
    rg9.6: [[0.5, 0.05], [1.0, 0.1]]
    rg4.8: [[0.25, 0.05], [0.5, 0.1]]
  bending:                # fig:varyBending, at r_g 4.8
    mu_b: [0.02, 0.05, 0.1, 0.2]
    eta: [0.0, 8.0]
  poisson:                # fig:varyPoissonRatio: nu = lambda / (lambda + 2 mu) in 2D
    nu: 0.375
    eta: [0.0, 2.0, 4.0, 8.0, 16.0]
  division:               # fig:cellDivision
    eta: [0.0, 8.0]
    area_factor: 2.0
  uniform:                # fig:lockhartHomogeneousGrowth (b): one rate for every cell
    kappa: 0.5

figures:
  area_start: 665.0       # common A_T grid for curves
  area_stop: 850.0
  area_points: 38
  snapshot_areas: [720.0, 785.0, 850.0]
  feedback_eta: 8.0       # the "with feedback" case of the paired panels
