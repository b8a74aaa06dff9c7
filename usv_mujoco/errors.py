"""Error types shown to users as one clear line (see ``cli.main``)."""


class UsvError(Exception):
    """Bad input or an unrecoverable condition; the message is shown as-is.

    The CLI prints ``usv-mujoco: error: <message>`` and exits with status 2.
    """


class DescriptionError(UsvError):
    """The vessel description (xacro/URDF/MJCF/params) cannot be used."""


class DivergenceError(UsvError):
    """The simulated state became non-finite or physically absurd."""


class UsvWarning(UserWarning):
    """Something was adjusted or is doubtful but the run goes on (a clamped command, a coarse dt).

    The CLI prints ``usv-mujoco: warning: <message>``.
    """
