"""pytest configuration shared by the tests and the doctests of ``perimctl``.

Plots are headless everywhere: the Agg backend is selected before any test or
docstring example imports pyplot, so examples need not select it themselves.

Property tests (hypothesis) draw new examples on every developer run; under CI
(``CI`` set, as the CI entry point runs) they use hypothesis's derandomised
profile, so a CI run is reproducible: the same examples every time.
"""

import os

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
