"""Fluid memory of the radiation forces for a Cummins-equation time-domain model (docs/theory/radiation_memory.md).

Conventions: complex amplitudes with e^{i omega t}; modes (sway, heave, roll, pitch, yaw); A(omega), B(omega) are
(n_omega, 5, 5) real arrays on an increasing frequency grid (rad/s), possibly non-symmetric and with B(omega) not
tending to zero (forward-speed strip theory). The time-domain radiation force is

    -F_rad = A_inf xdd + B_inf xd + C_speed x + mu(t),      mu(t) = int_0^t K(t - s) xd(s) ds,

    K(t) = (2/pi) int_0^inf (B(w) - B_inf) cos(w t) dw,
    K^(i w) = int_0^inf K(t) e^{-i w t} dt = (B(w) - B_inf) + i w (A(w) - A_inf - D/w^2),      C_speed = -D.

D/w^2 is the part of A(omega) that is not the Kramers-Kronig (Ogilvie) partner of B(omega): the forward-speed terms of
a strip theory (U/w^2 B33-type terms in A35, U^2/w^2 A22 in A66, ...) that behave like a frequency-independent
stiffness. It is estimated from the data (zero when the data are Kramers-Kronig consistent, e.g. at zero speed).

Modules: spectrum (quadratures, the spectrum of B - B_inf and its tail) -> kernels (K(t), Ogilvie relations) ->
infinite_frequency (A_inf, B_inf, D) -> state_space (rational fit, realisation) -> reduction (balanced
truncation) -> stepping (exact hold
discretisation, reference convolution); defaults: the documented fit settings.

API
    estimate_infinite_frequency(omega, A, B, A_inf_hint=None, ...) -> InfiniteFrequencyEstimate (unpacks to A_inf, B_inf)
    retardation_functions(omega, B, B_inf, t, ...) -> K (n_t, 5, 5)
    ogilvie_added_mass(omega, K, t, A_inf, D=None) -> A(omega) from K(t)
    fit_state_space(omega, A, B, A_inf, B_inf, ...) -> RadiationStateSpace (Ar, Br, Cr; report())
    convolution_memory(K, dt, xd) -> mu (direct trapezoidal convolution, the reference)
    discretise(ss, dt, method="zoh") -> DiscreteRadiationStateSpace (exact ZOH / FOH stepping)
    build_memory(omega, A, B, A_inf_hint=None, **fit) -> RadiationStateSpace with .estimate (the two steps in one)
    hold_discretisation(Ac, Bc, dt, method) -> (Phi, G0, G1) (exact ZOH / FOH of any linear system)
    balanced_truncation(Ar, Br, Cr, omega, rtol=REDUCTION_RTOL) -> ReducedMemory (the smallest order that keeps every
        coupling's response to rtol of its own size, in real modal form); state_space_response(Ar, Br, Cr, omega)
"""

from hydro.constants import MODES  # noqa: F401
from hydro.timedomain.memory.defaults import *  # noqa: F401,F403
from hydro.timedomain.memory.defaults import TAPER_FRACTION  # noqa: F401
from hydro.timedomain.memory.infinite_frequency import InfiniteFrequencyEstimate, estimate_infinite_frequency  # noqa: F401
from hydro.timedomain.memory.kernels import (memory_frequency_response, ogilvie_added_mass,  # noqa: F401
                                            retardation_functions, significant_couplings, truncation_time)
from hydro.timedomain.memory.spectrum import TailModel, _filon, _tail_integral, fit_tail  # noqa: F401
from hydro.timedomain.memory.state_space import (CouplingFit, RadiationStateSpace, build_memory,  # noqa: F401
                                                fit_state_space)
from hydro.timedomain.memory.reduction import (ReducedMemory, balanced_truncation, reduction_grid,  # noqa: F401
                                              state_space_response)
from hydro.timedomain.memory.stepping import (DiscreteRadiationStateSpace, convolution_memory, discretise,  # noqa: F401
                                             hold_discretisation)
