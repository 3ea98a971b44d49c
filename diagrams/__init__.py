"""Closed-loop diagrams of the paper's Fig. 1, the registry of laws, the engines that run them."""

from . import registry
from .loops import CONTROLLERS, make_indi_loop, make_loop, make_ndi_ndo_loop
from .registry import Controller, register
from .simulate import Run, simulate_control

__all__ = ["CONTROLLERS", "Controller", "Run", "make_indi_loop", "make_loop",
           "make_ndi_ndo_loop", "register", "registry", "simulate_control"]
