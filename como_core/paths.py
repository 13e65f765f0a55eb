"""Where CoMo finds things, defined once: the bundled assets, the user's cache, the shared data.

The assets (default models, evaluator, samples, pose bank) are package data of ``como_core``,
found through ``importlib.resources`` so that a wheel or a non-editable install has them too.
Data never comes from one machine's absolute folder: an argument, ``$COMO_SHARED_DATA``, a
``shared/data`` folder beside or above the source checkout, or the user's cache.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

# A wheel installs unpacked, so the package's files are a real folder (zip imports are not supported).
ASSETS = Path(str(resources.files("como_core") / "assets"))
MODELS = ASSETS / "models"                            # the default decoder and generator
EVALUATOR = ASSETS / "evaluator" / "evaluator"        # the Table 1 evaluator (a checkpoint stem)
SAMPLES = ASSETS / "samples"
REFERENCE_SAMPLE = SAMPLES / "humanml3d_012314.npy"   # HumanML3D clip, MIT: the studio's default
POSEBANK = ASSETS / "posebank.npz"
DEEPMIMIC_URDF = ASSETS / "deepmimic" / "humanoid.urdf"


def cache_dir() -> Path:
    """$COMO_CACHE, else ~/.cache/como: the dataset cache, extracted archives, text embeddings."""
    return Path(os.environ.get("COMO_CACHE") or Path.home() / ".cache" / "como")


def source_checkout() -> Path | None:
    """The source tree this package runs from (the folder holding pyproject.toml), or None when
    it is installed."""
    root = Path(__file__).resolve().parent.parent
    return root if (root / "pyproject.toml").is_file() else None


def shared_data(explicit: str | Path | None = None,
                checkout: Path | None = source_checkout()) -> Path | None:
    """The shared data folder (Bandai archives, DeepMimic clips, samples), or None.

    In order: ``explicit``, $COMO_SHARED_DATA, ``shared/data`` beside or above the source
    ``checkout`` (None for an installed package), ``<cache>/shared-data``. An explicit or
    environment folder is taken as given, so a wrong one fails loudly where it is read instead of
    falling through to another.
    """
    given = explicit or os.environ.get("COMO_SHARED_DATA")
    if given:
        return Path(given)
    found = [p / "shared" / "data" for p in checkout.parents] if checkout else []
    found.append(cache_dir() / "shared-data")
    return next((p for p in found if p.is_dir()), None)
