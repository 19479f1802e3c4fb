"""The rotation law of a rigid body with two mirror symmetries (CONVENTIONS.md):

    Omega(phi) = -1/2 + (B/2) cos 2 phi,      B = 1 + 2 Omega(0)  (effective Bretherton parameter).

|B| < 1 tumbles with the full-revolution period T = 4 pi / sqrt(1 - B^2); B > 1 aligns at phi_c with
cos 2 phi_c = 1/B and dOmega/dphi = -B sin 2 phi_c < 0. Near the critical slip length B -> 1, and both
formulas, written in B, lose digits to cancellation (B - 1 formed from B). The law is therefore held by
Omega(0) = (B - 1)/2 itself:

    tan 2 phi_c = 2 sqrt(Omega(0) (1 + Omega(0))),      T = 2 pi / sqrt(-Omega(0) (1 + Omega(0))),

which are exact rewritings with no subtraction of nearly equal numbers. Light (numpy only).
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BrethertonLaw:
    """Omega(phi) of a doubly symmetric rigid body, from ``omega_zero`` = Omega(phi = 0)."""

    omega_zero: float

    @property
    def bretherton(self) -> float:
        """B = 1 + 2 Omega(0)."""
        return 1.0 + 2.0 * self.omega_zero

    @property
    def aligns(self) -> bool:
        """B > 1: a stable orientation phi_c exists."""
        return self.omega_zero > 0.0

    def omega(self, phi: float | np.ndarray) -> float | np.ndarray:
        """Omega(phi) = -1/2 + (B/2) cos 2 phi, written as Omega(0) - B sin^2 phi."""
        return self.omega_zero - self.bretherton * np.sin(np.asarray(phi)) ** 2

    @property
    def aligned_angle(self) -> float:
        """Stable angle phi_c in (0, pi/4) (B > 1), cancellation-free near B = 1."""
        if not self.aligns:
            raise ValueError(f"Omega(0) = {self.omega_zero:g} <= 0 (B <= 1): the body tumbles and has no phi_c")
        return 0.5 * math.atan(2.0 * math.sqrt(self.omega_zero * (1.0 + self.omega_zero)))

    @property
    def slope_at_aligned_angle(self) -> float:
        """dOmega/dphi = -B sin 2 phi_c at the stable angle (negative)."""
        return -self.bretherton * math.sin(2.0 * self.aligned_angle)

    @property
    def period(self) -> float:
        """Full-revolution tumbling period (|B| < 1), cancellation-free near B = 1."""
        if not -1.0 < self.omega_zero < 0.0:
            raise ValueError(
                f"Omega(0) = {self.omega_zero:g} (B = {self.bretherton:g}): a body with |B| >= 1 does not tumble"
            )
        return 2.0 * math.pi / math.sqrt(-self.omega_zero * (1.0 + self.omega_zero))
