"""grasptool: feature-based fast grasping of unknown objects from point clouds.

Subpackages and modules load on first use (lazy_loader, names in __init__.pyi), as in
scikit-image: `import grasptool` costs nothing, and `from grasptool import grasping` gives a
package whose algorithm modules import when first reached (`grasping.cshape.plan`). Modules
keep their imports at the top, so the dependency graph stays readable and a one-cloud call
loads only what it uses.
"""

import lazy_loader as lazy

__version__ = "0.1.0"

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
__all__ = [*__all__, "__version__"]
