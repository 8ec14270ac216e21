"""Formulations of the flight dynamics: the same physics in different variables.

Each module builds a base.Formulation from the jumper model and its aerodynamics:

    closed_loop   Eq. (4)-(5) with the PD feedback, 38 states (the paper's; validation)
    reduced       the NDI loop without its redundant states, 30 states (the default)
    implicit      reduced, with the fibre velocities algebraic (force equilibria)
    implicit_body reduced, with the uncontrolled accelerations algebraic (RNEA residual)
    torque        joint torques as controls, Pinocchio ABA, 14 states (no muscles)
"""
from __future__ import annotations

from importlib import import_module

FORMULATIONS = ("reduced", "closed_loop", "implicit", "implicit_body", "torque")


def build_formulation(name: str, model, aero, activation_margin: float = 0.5):
    """The formulation `name` of the jumper `model` with the aerodynamics `aero`
    (aerodynamics.aero_env_function); activation_margin: muscle_rows.bounds."""
    if name not in FORMULATIONS:
        raise ValueError(f"formulation must be one of {', '.join(FORMULATIONS)}, got {name!r}")
    module = import_module(f"{__name__}.{name}")
    if name == "torque":
        return module.formulation(model, aero)
    return module.formulation(model, aero, activation_margin)
