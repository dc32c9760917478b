# Pipeline configuration: every run, grid and figure setting of `snakemake all`.
# config/README.md explains each key. Scene keys follow simulator/scene.py (DEFAULTS).
scene: paper              # name of this configuration; runs go to results/runs/<scene>/<params>/
seed: 1                   # base seed; replicate r of a grid point uses seed + r
replicates: 1             # noise replicates per grid point (curves show mean and spread if > 1)

base:                     # scene keys shared by every run (merged onto the simulator defaults)
  lattice: {rings: 10}
  primordium: {axial: [-3, 4]}
  stop: {area_total: 850.0, max_steps: 1500}
  growth: {dt: 4.0}       # Heun (the default integrator); at L = 10 dt = 8 is 2.5 % off in h (benchmarks/timestep_check.py)
  output: {vertices_every: 1}    # every step: Heun dt = 4 takes ~40-80 steps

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
  area_start: 666.0       # common A_T grid for curves (the relaxed dome has A_T = 665.5)
  area_stop: 850.0
  area_points: 38
  snapshot_areas: [720.0, 785.0, 850.0]
  feedback_eta: 8.0       # the "with feedback" case of the paired panels

verification:             # `snakemake verify` (part of `all`): numerics, not physics
  base:                   # the reference scene of the work-precision study (noise off)
    lattice: {rings: 7}
    primordium: {axial: [-1, 2]}
    growth: {kappa_f: 0.5, kappa_s: 0.1, eta: 8.0, noise: 0.0}
    stop: {area_ratio: 1.278, area_total: null, max_steps: 20000}
    output: {vertices_every: 50}
  dt: [1.0, 0.5, 0.25, 0.125, 0.0625]      # Euler; gtol fixed at tight_gtol
  heun_dt: [16.0, 8.0, 4.0, 2.0, 1.0]   # fixed steps (no rejection), gtol fixed at tight_gtol
  gtol: [1.0e-3, 1.0e-4, 1.0e-5]   # at Euler dt = 1 and at the default Heun stepping
  tight_gtol: 1.0e-6
  quasi_static_steps: 6   # saved steps of the paper's reference run re-relaxed at tight_gtol
  paper_size:             # the time step at the paper's tissue: `base` above (L = 10) plus these keys
    base:
      growth: {kappa_f: 0.5, kappa_s: 0.1, eta: 8.0, noise: 0.0}
      stop: {area_total: 851.0}
      output: {vertices_every: 50}
    euler_dt: [1.0, 0.5]
    heun_dt: [8.0, 4.0, 2.0]
    areas: [800.0, 850.0]
  stability_base:         # the stiff and extreme cases run on this small dome
    lattice: {rings: 5}
    primordium: {axial: [-1, 2]}
    growth: {kappa_f: 0.5, kappa_s: 0.1, eta: 8.0}
    stop: {area_ratio: 1.278, area_total: null, max_steps: 400}
    relax: {max_seconds: 30.0}
  stability:              # case name -> scene overrides
    mu_0.01: {mechanics: {mu: 0.01}}
    mu_100: {mechanics: {mu: 100.0}}
    pressure_x0.1: {mechanics: {pressure: 0.00125875}}
    pressure_x10: {mechanics: {pressure: 0.125875}}
    bending_0: {mechanics: {mu_b: 0.0}}
    bending_10: {mechanics: {mu_b: 10.0}}
    eta_64: {growth: {eta: 64.0}}
    rg_past_10: {growth: {kappa_f: 2.0}}
    dt_4_euler: {growth: {integrator: euler, dt: 4.0}}
    dt_64_heun: {growth: {dt: 64.0}}   # rejections halve it as needed
    vertex_noise: {lattice: {jitter: 0.1}}
    shrunk_wall: {lattice: {pinch_wall: 0.01}}
    nearly_flat: {lattice: {radius: 200.0}}
    no_barrier: {mechanics: {barrier_stiffness: 0.0}}
