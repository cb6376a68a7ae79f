"""Single-track model of a pusher articulated bus: parameters, nonlinear and linear models."""
from .params import VehicleParams, load_case, LOAD_CASES
from .linear import linear_model, LinearModel

__all__ = ["VehicleParams", "load_case", "LOAD_CASES", "linear_model", "LinearModel"]
