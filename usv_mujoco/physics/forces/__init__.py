"""Force models: pure functions of state, time and parameters → body-frame wrenches.

Every wrench is a 6-vector ``[Fx, Fy, Fz, Mx, My, Mz]`` in body FLU axes,
the moment taken about the vessel's centre of mass [N, N m]. Only
:mod:`usv_mujoco.physics.simulation` writes them into MuJoCo (``xfrc_applied``).
"""
