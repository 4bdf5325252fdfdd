"""allocation."""

__all__: list[str] = []
