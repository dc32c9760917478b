# Small CI configuration: the same rules on a 127-cell dome (L = 7) and coarse grids. The
# primordium sits 2 rings from the summit so that its boundary rings stay clear of the fixed
# base and its mirror patch is meristem (L = 5 had boundary cells on the base ring).
# The tissue grows by the paper's factor 850/665 = 1.278 from its relaxed area.
scene: ci
seed: 1
replicates: 1
base:
  lattice: {rings: 7}
  primordium: {axial: [-1, 2]}
  stop: {area_total: 393.6, max_steps: 1500}
  output: {vertices_every: 1}    # every step: the default Heun dt = 8 takes ~30-60 steps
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
  area_start: 308.5
  area_stop: 393.0
  area_points: 21
  snapshot_areas: [333.0, 363.0, 393.0]
  feedback_eta: 8.0
verification:
  base:
    lattice: {rings: 5}
    primordium: {axial: [-1, 2]}
    growth: {kappa_f: 0.5, kappa_s: 0.1, eta: 8.0, noise: 0.0}
    stop: {area_ratio: 1.278, area_total: null, max_steps: 20000}
    output: {vertices_every: 50}
  dt: [1.0, 0.5, 0.25]
  heun_dt: [8.0, 2.0]
  gtol: [1.0e-3, 1.0e-4, 1.0e-5]
  tight_gtol: 1.0e-6
  quasi_static_steps: 3
  stability_base:
    lattice: {rings: 4}
    primordium: {axial: [0, 1]}
    growth: {kappa_f: 0.5, kappa_s: 0.1, eta: 8.0}
    stop: {area_ratio: 1.278, area_total: null, max_steps: 200}
    relax: {max_seconds: 20.0}
  stability:
    mu_0.01: {mechanics: {mu: 0.01}}
    eta_64: {growth: {eta: 64.0}}
    shrunk_wall: {lattice: {pinch_wall: 0.01}}
    no_barrier: {mechanics: {barrier_stiffness: 0.0}}
