"""Force laws: one compiled scalar function per law, of the state and the law's own parameter record.

Every wrench is a 6-vector ``[Fx, Fy, Fz, Mx, My, Mz]`` in body FLU axes, the moment taken about the
vessel's centre of mass [N, N m]. Most laws are pure functions; the thrusters' lag and saturation flags and
the wind's gust are state the kernel advances with them. Each module builds its law's record from the
values it takes (:mod:`usv_mujoco.physics.values`, :mod:`usv_mujoco.description.params`); the kernel
(:mod:`usv_mujoco.physics.kernel`) composes the laws and is the one adapter that writes their sum into
MuJoCo's ``xfrc_applied``.
"""
