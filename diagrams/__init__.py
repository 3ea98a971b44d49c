"""Closed-loop diagrams of the paper's Fig. 1 and the engines that run them."""

from .loops import CONTROLLERS, make_indi_loop, make_loop, make_ndi_ndo_loop
from .simulate import Run, simulate_control

__all__ = ["CONTROLLERS", "Run", "make_indi_loop", "make_loop", "make_ndi_ndo_loop",
           "simulate_control"]
