"""How a specimen is loaded and when a test stops: one frozen set of knobs for every test."""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxdem.common.validation import check_range
from jaxdem.engine.scene import TIME_STEP_RULES

# the safety factors on the spectral limit 2/ω_max, from the time–error front of
# docs/engine_notes.md ("The spectral time step"): at 0.8 the 2D compression's UCS came out
# 17.7 % high (contacts that close under load raise ω_max past 2/Δt), at 0.3–0.7 within
# 2.6 % of the converged reference like the PFC default; SPECTRAL_SAFETY, used when a user
# picks the rule without a factor, keeps a margin below that edge
SPECTRAL_SAFETY_MAX = 0.7
SPECTRAL_SAFETY = 0.5


@dataclasses.dataclass(frozen=True)
class Loading:
    """How a specimen is loaded and when the test stops.

    ``velocity`` [m/s] terminal speed of each platen (or grip), reached over ``ramp_steps``
    steps (the thesis ramps 0.05 m/s in 0.005 m/s increments, MODEL.md §14.1); the test stops
    when the stress has fallen below ``stop_fraction`` of its peak, or after ``max_steps``;
    ``record_every`` steps between records; ``safety`` the time-step safety factor;
    ``confine_steps`` the most steps of a first stage (confinement, or a Brazilian disk's
    seating); ``seating_stress`` [Pa] the nominal stress a Brazilian disk is first seated at
    between servo-held walls (0: no seating stage); ``wall_friction`` μ_w of the Brazilian
    loading walls (the platens of the uniaxial tests are frictionless, A16);
    ``rigid_restraint`` remove the Brazilian disk's rigid sideways drift and rolling after
    every step (frictionless walls resist neither; off by default);
    ``strain_rate_reference`` [m] a Brazilian disk of diameter D is loaded at ``velocity`` ×
    D/``strain_rate_reference`` (the same strain rate V/D at every size; 0: at ``velocity``).

    Accuracy knobs of the time integration and contact search (defaults: none of them
    changes anything; see :mod:`jaxdem.studies.accuracy` for what they cost and save):
    ``density_scale`` s ≥ 1 density scaling (inertial masses raised so that the critical
    step, and with it the time step, is s × the unscaled one; quasi-static only, it slows
    waves s-fold); ``skin`` the neighbor-list skin as a fraction of the mean radius (None:
    the scene's 0.1); ``rebuild_at`` the rebuild test, the fraction of the skin a particle
    may move before the free-contact list is rebuilt (0.5 is exact; unbatched runs only,
    :class:`jaxdem.physics.neighbors.NeighborSpec`); ``time_step`` the critical-step rule
    ``safety`` multiplies: 'pfc' (PFC's per-particle estimate, a lower bound of the limit) or
    'spectral' (the central differences' own limit 2/ω_max of the scene's springs,
    :func:`jaxdem.engine.stability.spectral_time_step`; ``safety`` at most
    :data:`SPECTRAL_SAFETY_MAX`, since the limit itself leaves no margin for contacts that
    close during the run).
    """

    velocity: float = 0.05
    ramp_steps: int = 2000
    stop_fraction: float = 0.7
    max_steps: int = 400_000
    record_every: int = 100
    safety: float = 0.8
    confine_steps: int = 40_000
    seating_stress: float = 0.0
    wall_friction: float = 0.0
    rigid_restraint: bool = False
    strain_rate_reference: float = 0.0
    density_scale: float = 1.0
    skin: float | None = None
    rebuild_at: float = 0.5
    time_step: str = "pfc"

    def __post_init__(self) -> None:
        check_range("velocity [m/s]", self.velocity, 0.0, 50.0, low_open=True)
        check_range("ramp_steps", self.ramp_steps, 0, 10**8)
        check_range("stop_fraction", self.stop_fraction, 0.0, 1.0, high_open=True)
        check_range("max_steps", self.max_steps, 1, 10**10)
        check_range("record_every", self.record_every, 1, 10**6)
        check_range("safety", self.safety, 0.0, 1.0, low_open=True)
        check_range("confine_steps", self.confine_steps, 1, 10**10)
        check_range("seating_stress [Pa]", self.seating_stress, 0.0, 1e8)
        check_range("wall_friction", self.wall_friction, 0.0, 10.0)
        check_range("strain_rate_reference [m]", self.strain_rate_reference, 0.0, 100.0)
        check_range("density_scale", self.density_scale, 1.0, 1e4)
        if self.skin is not None:
            check_range("skin [mean radii]", self.skin, 0.0, 10.0, low_open=True)
        check_range("rebuild_at", self.rebuild_at, 0.0, 1.0, low_open=True)
        if self.time_step not in TIME_STEP_RULES:
            raise ValueError(f"time_step must be one of {TIME_STEP_RULES}, got "
                             f"{self.time_step!r}")
        if self.time_step == "spectral":
            check_range("safety (with time_step 'spectral')", self.safety, 0.0,
                        SPECTRAL_SAFETY_MAX, low_open=True)

    def scene_kwargs(self, radius: np.ndarray) -> dict:
        """The keywords of :func:`jaxdem.engine.scene.build_scene` for the accuracy knobs, given the
        particle radii [m] (the skin is a fraction of their mean)."""
        return dict(density_scale=self.density_scale, rebuild_at=self.rebuild_at,
                    time_step=self.time_step,
                    skin=None if self.skin is None else self.skin * float(np.mean(radius)))


    def attrs(self) -> dict:
        """Every knob as a result attribute, SI with the unit in the name (the skin in mean
        radii; the scene's default 0.1 when None).

        Returns:
            A dict of netCDF attributes.
        """
        return dict(ramp_steps=self.ramp_steps, stop_fraction=self.stop_fraction,
                    max_steps=self.max_steps, record_every=self.record_every,
                    safety=self.safety, first_stage_max_steps=self.confine_steps,
                    seating_stress_pa=self.seating_stress, wall_friction=self.wall_friction,
                    rigid_restraint=int(self.rigid_restraint),
                    strain_rate_reference_m=self.strain_rate_reference,
                    density_scale=self.density_scale,
                    neighbor_skin_radii=0.1 if self.skin is None else self.skin,
                    rebuild_at=self.rebuild_at, time_step=self.time_step)
