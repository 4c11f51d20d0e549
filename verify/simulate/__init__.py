"""Stage: closed-loop simulation of the learning and repetitive controllers.

``simulate(case)`` builds the case's robot (nominal parameters) and
disturbance as CasADi expressions straight from the sympy model, closes the
loop with the case's scheme (Bouakrif et al.'s DO-ILC, Tayebi's adaptive
ILC laws, Sadegh et al.'s DCCL, DCAL, RCL and HRCL), runs the trials on a
compiled fixed-step path (RK4, or the L-stable RODAS3 where the loop is too
stiff for it), checks it against a half-step run and CVODES (and runs it
on CVODES where the fixed step does not resolve the loop), checks every
trial against the envelope the constants are certified over, and judges
the theorem's Lyapunov-like sequence: non-increasing, rises, or not
resolved; ``plot(result, folder)`` draws the papers' figures.
"""

from verify.simulate.constants import CONSTANTS, model_constants
from verify.simulate.plots import plot
from verify.simulate.result import SimulationDiverged, SimulationResult, TrialRecord
from verify.simulate.run import (
    DEFAULT_EPS,
    DEFAULT_ITERATIONS,
    DEFAULT_STEP,
    POSITION_BOUND,
    VELOCITY_BOUND,
    simulate,
    simulate_reference,
)
from verify.simulate.schemes import SCHEMES, required_constants

__all__ = [
    "CONSTANTS",
    "DEFAULT_EPS",
    "DEFAULT_ITERATIONS",
    "DEFAULT_STEP",
    "POSITION_BOUND",
    "SCHEMES",
    "VELOCITY_BOUND",
    "SimulationDiverged",
    "SimulationResult",
    "TrialRecord",
    "model_constants",
    "plot",
    "required_constants",
    "simulate",
    "simulate_reference",
]
