"""The physics: the simulation, the fleet, the compiled kernel and its force laws, frames, hydrostatics."""
