# Small CI configuration: the same rules on a 61-cell dome (L = 5) and coarse grids.
# The tissue grows by the paper's factor 850/665 = 1.278 from its relaxed area (145.8).
scene: ci
seed: 1
replicates: 1
base:
  lattice: {rings: 5}
  primordium: {axial: [-1, 2]}
  stop: {area_total: 186.3, max_steps: 800}
  output: {vertices_every: 10}
defaults: {kappa_f: 0.5, kappa_s: 0.1, eta: 0.0, mu_b: 0.1, lam: 0.0, division: false}
grids:
  rg_sweep: {kappa_s: 0.05, kappa_f: [0.05, 0.25, 0.5]}
  eta_sweep:
    eta: [0.0, 8.0]
    rates: {rg4.8: [0.5, 0.1], rg9.4: [0.5, 0.05]}
  equal_rg:
    rg9.6: [[0.5, 0.05], [1.0, 0.1]]
    rg4.8: [[0.25, 0.05], [0.5, 0.1]]
  bending: {mu_b: [0.05, 0.1], eta: [0.0, 8.0]}
  poisson: {nu: 0.375, eta: [0.0, 8.0]}
  division: {eta: [0.0, 8.0], area_factor: 2.0}
  uniform: {kappa: 0.5}
figures:
  area_start: 146.0
  area_stop: 186.0
  area_points: 21
  snapshot_areas: [158.0, 172.0, 186.0]
  feedback_eta: 8.0
