"""Vallado's piecewise exponential atmosphere (built-in table).

Source: D. A. Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed. (2013),
Table 8-4 "Exponential atmospheric model" (after CIRA-72 / US Standard Atmosphere 1976).
Published constants transcribed as ``(base height h0 [m], nominal density rho0 [kg/m^3],
scale height H [m])``; ``rho = rho0 exp(-(h - h0)/H)`` for ``h0 <= h < next h0``.
"""

# (h0 [m], rho0 [kg/m^3], H [m])
VALLADO_TABLE = (
    (0e3, 1.2250e+00, 7249.0),
    (25e3, 3.8990e-02, 6349.0),
    (30e3, 1.7740e-02, 6682.0),
    (40e3, 3.9720e-03, 7554.0),
    (50e3, 1.0570e-03, 8382.0),
    (60e3, 3.2060e-04, 7714.0),
    (70e3, 8.7700e-05, 6549.0),
    (80e3, 1.9050e-05, 5799.0),
    (90e3, 3.3960e-06, 5382.0),
    (100e3, 5.2970e-07, 5877.0),
    (110e3, 9.6610e-08, 7263.0),
    (120e3, 2.4380e-08, 9473.0),
    (130e3, 8.4840e-09, 12636.0),
    (140e3, 3.8450e-09, 16149.0),
    (150e3, 2.0700e-09, 22523.0),
    (180e3, 5.4640e-10, 29740.0),
    (200e3, 2.7890e-10, 37105.0),
    (250e3, 7.2480e-11, 45546.0),
    (300e3, 2.4180e-11, 53628.0),
    (350e3, 9.5180e-12, 53298.0),
    (400e3, 3.7250e-12, 58515.0),
    (450e3, 1.5850e-12, 60828.0),
    (500e3, 6.9670e-13, 63822.0),
    (600e3, 1.4540e-13, 71835.0),
    (700e3, 3.6140e-14, 88667.0),
    (800e3, 1.1700e-14, 124640.0),
    (900e3, 5.2450e-15, 181050.0),
    (1000e3, 3.0190e-15, 268000.0),
)
