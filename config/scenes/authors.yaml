# The authors' exact energy: Meyer mixed areas and the unsmoothed elastic term with the rest
# shape kept coaxial with M (co-rotating).
# Both have kinks that stall a gradient method near the round-off floor; the relaxation
# tolerance is therefore looser than the default's.
name: authors
seed: 1
lattice:
  rings: 10
primordium:
  axial: [-3, 4]
mechanics:
  mixed_area: meyer
  gap_smoothing: 0.0
  rest_frame: coaxial
growth:
  kappa_f: 0.5
  kappa_s: 0.1
  eta: 8.0
relax:
  gtol: 1.0e-4
stop:
  area_total: 850.0
