"""usv-mujoco: the WAM-V unmanned surface vessel on MuJoCo.

Light import: submodules load MuJoCo only when used.

    from usv_mujoco.simulation import Simulation
    sim = Simulation("wamv")
    sim.step({"left": 0.5, "right": 0.5})
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
