"""pytest configuration shared by the tests and the doctests of ``perimctl``.

Plots are headless everywhere: the Agg backend is selected before any test or
docstring example imports pyplot, so examples need not select it themselves.
"""

import matplotlib

matplotlib.use("Agg")
