"""The plants: floating-base Mari-2 on penalty foot-corner contacts (issue 3), and MuJoCo.

Semi-implicit Euler at 0.5 ms over Pinocchio's forward dynamics, eight penalty corners
with stick/slip anchors on a terrain, a stability advisor for the contact springs, and
loud failures. See :mod:`sim.simulator`. :mod:`sim.plant` says what a plant is;
:mod:`sim.mujoco_plant` (the optional extra ``mujoco``, not imported here) is the second
one, its model written by :mod:`sim.mjcf`.
"""

from sim.advisor import ContactAdvice, ContactStabilityWarning, advise, advise_limits
from sim.contact import ContactParams, CornerContacts
from sim.mjcf import MujocoParams, mjcf_from_pinocchio
from sim.plant import Plant, PlantFailure
from sim.simulator import (
    LEDGER_TERMS,
    N_CORNERS,
    EnergyLedger,
    EnergyTerms,
    Push,
    SimParams,
    SimulationDiverged,
    Simulator,
    StateHistory,
    StepReport,
)
from sim.terrain import Flat, Slope, Step, Terrain

__all__ = [
    "LEDGER_TERMS",
    "N_CORNERS",
    "ContactAdvice",
    "ContactParams",
    "ContactStabilityWarning",
    "CornerContacts",
    "EnergyLedger",
    "EnergyTerms",
    "Flat",
    "MujocoParams",
    "Plant",
    "PlantFailure",
    "Push",
    "SimParams",
    "SimulationDiverged",
    "Simulator",
    "Slope",
    "StateHistory",
    "Step",
    "StepReport",
    "Terrain",
    "advise",
    "advise_limits",
    "mjcf_from_pinocchio",
]
