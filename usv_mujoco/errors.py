"""Error types shown to users as one clear line (see ``cli.main``)."""


class UsvError(Exception):
    """Bad input or an unrecoverable condition; the message is shown as-is.

    The CLI prints ``usv-mujoco: error: <message>`` and exits with status 2.
    """


class DescriptionError(UsvError):
    """The vessel description (xacro/URDF/MJCF/params) cannot be used."""


class DivergenceError(UsvError):
    """The simulated state became non-finite or physically absurd."""
