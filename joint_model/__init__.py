"""Hydraulic articulation joint of a pusher articulated bus: components, designs, integrator."""
from .circuit import Circuit, Outputs, Settings
from .design import Design, DesignError, load_design, shipped_designs
from .joint import HydraulicJoint, LinearJoint

__all__ = ["Circuit", "Outputs", "Settings", "Design", "DesignError", "load_design",
           "shipped_designs", "HydraulicJoint", "LinearJoint"]
