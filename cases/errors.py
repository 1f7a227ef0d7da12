"""The error every module of the application layer raises for bad input."""


class SceneError(ValueError):
    """An invalid scene: the message names the key and what is allowed."""
