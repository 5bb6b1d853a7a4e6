"""Vehicle plants as symbolic CasADi models."""
from models.vehicles.base import GRAVITY, LinearModel, Vehicle
from models.vehicles.full_car import FullCar, FullCarParams
from models.vehicles.half_car import HalfCar, HalfCarParams
from models.vehicles.quarter_car import QuarterCar, QuarterCarParams
from models.vehicles.quarter_car_seat import QuarterCarSeat, QuarterCarSeatParams

__all__ = ["GRAVITY", "LinearModel", "Vehicle", "QuarterCar", "QuarterCarParams",
           "QuarterCarSeat", "QuarterCarSeatParams", "HalfCar", "HalfCarParams", "FullCar",
           "FullCarParams"]
