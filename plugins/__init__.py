"""caplan's built-in plugins, registered through entry points like anyone else's."""

__all__: list[str] = []  # the plugins are reached through entry points, not from here
