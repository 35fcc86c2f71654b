from . import (
    timing,
)
