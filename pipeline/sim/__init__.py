"""A light Astrobee-in-the-ISS simulator: geometry, flight, sensors, faults, output.

Typical use::

    from pipeline.sim import Simulator
    sim = Simulator(mode="nominal", faults={"seed": 1, "closed_hatches": [["harmony", "columbus"]]})
    outcome = sim.move_to("jem")
    reading = sim.read_sensors()
"""

from .faults import FaultScenario, ScenarioError, ThrusterFailure, TimeWindow
from .flight import COLLISION_RADIUS_M, FLIGHT_MODES, GNC_RATE_HZ, FlightMode, flight_mode
from .geometry import CAPSULE_IDS, Box, Capsule, Hatch, KeepInVolume, Station, StationError, load_station
from .sensors import SensorReading
from .simulator import KeepInViolation, MoveOutcome, RobotState, Simulator, Trajectory

__all__ = [
    "Box", "CAPSULE_IDS", "COLLISION_RADIUS_M", "Capsule", "FLIGHT_MODES", "FaultScenario", "FlightMode",
    "GNC_RATE_HZ", "Hatch", "KeepInViolation", "KeepInVolume", "MoveOutcome", "RobotState", "ScenarioError",
    "SensorReading", "Simulator", "Station", "StationError", "ThrusterFailure", "TimeWindow", "Trajectory",
    "flight_mode", "load_station",
]
