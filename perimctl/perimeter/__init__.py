"""perimeter."""

__all__: list[str] = []
