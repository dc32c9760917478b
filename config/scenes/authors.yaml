# The authors' exact energy: Meyer mixed areas and the unsmoothed elastic term with the rest
# shape kept coaxial with M (co-rotating).
# Both have kinks that stall a gradient method near the round-off floor, so the relaxation
# tolerance is looser than the default's; without the fan barrier, exact relaxation follows
# the soft modes until a wall collapses and the run stops (it says where).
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
  barrier_stiffness: 0.0
growth:
  stress: authors       # sigma = mu A (M - M0) / tr M0 in the feedback
  driver: strain        # dM0/dt = k (M - M0) / tr M0
  kappa_f: 0.5
  kappa_s: 0.1
  eta: 8.0
  integrator: euler     # one growth update per relaxation, as theirs
  dt: 1.0
relax:
  gtol: 1.0e-4
stop:
  area_total: 850.0
