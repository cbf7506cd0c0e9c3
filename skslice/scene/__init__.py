"""From a depth frame and its instance labels to one ObjectCloud per object."""

__all__: list[str] = []
