"""The H2-optimal state feedback with the ISO road's shaping filter in the model: the LQR
peer of the MPC without preview.

The plant is augmented with the road's shaping filter (:mod:`controllers.road_model`),
one per road input (wheel track), ``ξ = [x; w]``::

    ξ̇ = [[A, L], [0, −a I]] ξ + [B; 0] u + [0; σ I] ξ_w,     z = [Cz, Ez] ξ + Dz u

with ``ξ_w`` white noise. On a car with several wheels each track is modelled as its own
ISO process, independent of the others (the rear track is in fact the front one delayed:
a causal design without preview cannot use that). The law ``u* = −K ξ = −K_x x − K_w w``
minimises the expected ride cost rate ``E[zᵀWz + uᵀRu]`` of
:class:`~controllers.ride_cost.RideCost` (the H2 norm from ``ξ_w`` to the weighted outputs):
``K`` from the Riccati equation of the augmented plant (its road mode is uncontrollable but
stable, ``a > 0``), with the cross term ``N = [Cz, Ez]ᵀ W Dz``. The optimal rate is
``q σ² P_ww`` for noise of intensity ``q`` (one-sided PSD 1: ``q = 1/2``) on one track,
:meth:`H2Controller.cost_rate`. As ``a → 0`` the gain tends to
:class:`~controllers.lqr.OutputLQR`'s on the deviation from the road equilibrium,
``K_w → −K_x E`` (``E = −A⁻¹L``). Clipped by the actuator, like every ideal-force law.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from controllers.base import ControlLaw, Controller
from controllers.lqr import lqr_gain
from controllers.ride_cost import RideCost
from controllers.road_model import ISORoadModel

__all__ = ["H2Controller"]


@dataclass(frozen=True)
class H2Controller(Controller):
    """LQR on the plant augmented with the ISO road's shaping filter (module docstring).

    Attributes
    ----------
    road_model : ISORoadModel
        The shaping filter (speed, class).
    cost : RideCost
        The weights.
    """

    road_model: ISORoadModel = field(default_factory=ISORoadModel)
    cost: RideCost = field(default_factory=RideCost)

    name = "lqr-h2"

    def __post_init__(self):
        if not isinstance(self.road_model, ISORoadModel):
            raise ValueError(f"road_model must be an ISORoadModel, got {self.road_model!r}")
        if not isinstance(self.cost, RideCost):
            raise ValueError(f"cost must be a RideCost, got {self.cost!r}")

    @property
    def label(self) -> str:
        return "LQR (H2, ISO road model)"

    def augmented(self, vehicle):
        """``(A, B, Bn, C, D)`` of ``ξ = [x; w]``: dynamics, force input, noise input,
        ride-cost outputs ``z = Cξ + Du``."""
        lin = vehicle.linear
        nx, nu, nw = vehicle.nx, vehicle.nu, lin.L.shape[1]
        Cz, Dz, Ez = self.cost.outputs(vehicle)
        a, sigma = self.road_model.pole, self.road_model.noise_gain
        A = np.block([[lin.A, lin.L], [np.zeros((nw, nx)), -a * np.eye(nw)]])
        B = np.vstack([lin.B, np.zeros((nw, nu))])
        Bn = np.vstack([np.zeros((nx, nw)), sigma * np.eye(nw)])
        return A, B, Bn, np.hstack([Cz, Ez]), Dz

    def design(self, vehicle):
        """``(K, P)``: the gain on ``ξ = [x; w]`` and the Riccati solution."""
        A, B, _, C, D = self.augmented(vehicle)
        W = self.cost.weights(vehicle)
        return lqr_gain(A, B, C.T @ W @ C, D.T @ W @ D + self.cost.R(vehicle.nu), C.T @ W @ D)

    def cost_rate(self, vehicle, K=None, intensity: float = 0.5) -> float:
        """Expected ride cost per second ``E[zᵀWz + uᵀRu]`` of the unclipped law
        ``u = −Kξ`` (default this design's ``K``) under the road's noise of ``intensity``
        (``q``; one-sided PSD 1 is ``q = 1/2``), from the closed loop's stationary
        covariance ``Σ``: ``A_cl Σ + Σ A_clᵀ + q B_n B_nᵀ = 0``."""
        A, B, Bn, C, D = self.augmented(vehicle)
        K = self.design(vehicle)[0] if K is None else np.atleast_2d(K)
        Acl, Ccl = A - B @ K, C - D @ K
        Sigma = solve_continuous_lyapunov(Acl, -intensity * Bn @ Bn.T)
        Q = Ccl.T @ self.cost.weights(vehicle) @ Ccl + K.T @ self.cost.R(vehicle.nu) @ K
        return float(np.trace(Q @ Sigma))

    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        K = self.design(vehicle)[0]
        Kx, Kw = ca.DM(K[:, :vehicle.nx]), ca.DM(K[:, vehicle.nx:])
        return ControlLaw.stateless("lqr_h2_law", vehicle,
                                    lambda x, w: -ca.mtimes(Kx, x) - ca.mtimes(Kw, w))
