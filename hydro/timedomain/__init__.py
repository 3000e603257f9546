"""The time domain: waves, the state-space radiation memory, the Cummins-equation model, the adapters' simulation
API and the NED/ENU frames."""

from hydro.timedomain.model import InputError, MemoryModel, ModelOutputs, ShipMotionModel  # noqa: F401
from hydro.timedomain.simulation import (IrregularSeaSpec, RegularWaveSpec, ShipSimulation,  # noqa: F401
                                         load_model_data)
