"""navigation."""

__all__: list[str] = []
