from . import (
    planes,
    timing,
)
