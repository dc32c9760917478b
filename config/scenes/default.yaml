# The paper's tissue and headline case: L = 10 rings (271 cells), primordium on the flank,
# r_g = 4.8 by Table S1's input rates (kappa_f, kappa_s) = (0.5, 0.1), feedback eta = 8,
# grown from the relaxed dome (A_T ~ 665) to A_T = 850. Every key not named here takes the
# default listed in simulator/scene.py (DEFAULTS); config/README.md explains each.
name: default
seed: 1
lattice:
  rings: 10
primordium:
  axial: [-3, 4]
growth:
  kappa_f: 0.5
  kappa_s: 0.1
  eta: 8.0
stop:
  area_total: 850.0
