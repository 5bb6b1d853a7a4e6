"""The thesis' printed results (Tables 7.1–7.9) and the choices made where it is silent.

The printed values are data, kept as the thesis gives them; :mod:`ocp.studies.reproduce`
runs ours beside them.
"""
from __future__ import annotations

from models.roads import BumpRoad, ISO8608Road, SineRoad, StepRoad

__all__ = ["THESIS", "CHOICES", "ROADS", "ROAD_TITLES", "TABLE_NUMBERS"]

ROADS = {"step": StepRoad(), "bump": BumpRoad(), "sine": SineRoad(),
         "iso_c": ISO8608Road("C", speed=20.0, seed=0)}
ROAD_TITLES = {"step": "Step", "bump": "Bump", "sine": "Sine wave", "iso_c": "Road type C"}

#: thesis Tables 7.1–7.4 (quarter car) and 7.6–7.9 (seat): RMS acceleration [m/s²]
#: (body; seat for the seat model) and RMS tyre deflection [m]; the seat tables'
#: passive column is the quarter car's
THESIS = {
    "quarter_car": {
        "step": {"passive": (0.8295, 3.359e-3), "lqr": (0.6655, 3.170e-3), "fuzzy": (0.6851, 2.866e-3)},
        "bump": {"passive": (0.6271, 1.565e-3), "lqr": (0.4492, 1.170e-3), "fuzzy": (0.3631, 9.907e-4)},
        "sine": {"passive": (5.319, 1.274e-2), "lqr": (3.281, 8.064e-3), "fuzzy": (2.687, 6.672e-3)},
        "iso_c": {"passive": (2.068, 4.949e-3), "lqr": (1.789, 4.593e-3), "fuzzy": (1.761, 4.107e-3)},
    },
    "quarter_car_seat": {
        "step": {"passive": (0.8295, 3.359e-3), "lqr": (0.2552, 2.879e-3), "fuzzy": (0.1668, 2.780e-3)},
        "bump": {"passive": (0.6271, 1.565e-3), "lqr": (0.5341, 1.073e-3), "fuzzy": (0.3323, 9.363e-4)},
        "sine": {"passive": (5.319, 1.274e-2), "lqr": (3.272, 5.163e-3), "fuzzy": (2.519, 5.480e-3)},
        "iso_c": {"passive": (2.068, 4.949e-3), "lqr": (0.9436, 4.809e-3), "fuzzy": (0.7655, 4.059e-3)},
    },
}
TABLE_NUMBERS = {"quarter_car": {"step": "7.1", "bump": "7.2", "sine": "7.3", "iso_c": "7.4"},
                 "quarter_car_seat": {"step": "7.6", "bump": "7.7", "sine": "7.8", "iso_c": "7.9"}}

CHOICES = (
    "run length 10 s at dt = 1 ms for every road; metrics over the whole run (the thesis "
    "gives neither)",
    "step: 0.07 m at t = 0.5 s through a first-order lag, tau = 0.01 s (thesis: 'a filter')",
    "bump: one 1-cos bump 0.05 m high, 5 m long at 20 m/s, from t = 0.5 s (thesis Fig. 4.4 "
    "has no numbers)",
    "sine: 0.07 m, 1 Hz, from t = 0 (fully specified; the steady state is 5.340 m/s^2 RMS in "
    "closed form, the thesis prints 5.319)",
    "road type C: ISO 8608 class C geometric mean Gd(n0) = 256e-6 m^3, harmonic superposition, "
    "seed 0, 20 m/s. The thesis' own Table 4.1 value (15.23e-6 m^3) and its shaping filter "
    "eq. 4.16 (pole 2*pi*n0 not scaled by speed, Simulink white noise of unstated sampling) "
    "cannot both hold; its passive 2.068 m/s^2 matches neither, so the ISO class is used",
    "LQR: the thesis weights Q = 1e6 diag(10,5,7,3), R = 1 (seat: Q2 = 1e9 diag(10,5,1,1,7,2), "
    "R2 = I) on our sign-corrected A, B, fed back as the thesis writes it, u = -Kx on the "
    "absolute state ('lqr'), and on the deviation from the equilibrium on the road under the "
    "wheel, u = -K(x - e*x_r), e = -A^-1 L ('lqr road-relative'). The thesis text does not "
    "say which (eq. 6.1 'u = -Kx'; displacements 'measured from their respective equilibrium "
    "positions'; its Simulink diagram is an image); the road-relative law reproduces its "
    "sine cell (Table 7.3: ours 0.620 / 0.631 of passive, thesis 0.617 / 0.633), the "
    "absolute one does not (0.773 / 0.778) - an inference from the numbers, not a statement "
    "of the thesis. Gains from the thesis' printed A (two typos) do not explain the gap "
    "(0.869 clipped, 0.913 unclipped on the sine). Neither law reproduces the step, bump "
    "and ISO cells, whose roads the thesis leaves underspecified, nor the seat tables",
    "FLC: Table 6.1 rules (rule 25 = ZE) on the smooth Gaussian surface, defaults of "
    "FuzzySettings (input sigma 0.15, output centres (-1,-0.6,-0.3,0,0.3,0.6,1), force 2 kN, "
    "seat force 300 N); 'thesis' scaling: inputs divided by the maxima of |x_s|, |v_s| "
    "(|x_p|, |v_p|) of the passive run on the same road, since the thesis' divide-by-the-"
    "run's-maximum needs the maxima in advance",
    "seat model: the suspension and seat dampers are both semi-active (0-4000 and 0-1000 "
    "N*s/m); thesis comparison = seat acceleration over the passive QUARTER CAR's body "
    "acceleration (as the thesis' tables do), fair comparison = over the passive seat model's "
    "seat acceleration",
)
