"""A 3D vertex model of shoot-apical-meristem growth with stress feedback.

Reimplements Khadka, Julien & Alim, "Feedback from tissue mechanics self-organizes efficient
outgrowth of plant organ", with exact analytic gradients and a gradient minimiser.
"""
__version__ = "0.1.0"
