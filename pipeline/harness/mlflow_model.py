"""The trained grounder as an mlflow model with a pyfunc flavour.

``dcg train`` logs every model directory it writes as an mlflow model (``MLmodel``,
the ``python_function`` flavour, the model directory as its one artifact), and with
``--register NAME`` registers it in the model registry, so mlflow's own tooling can
use it::

    import mlflow, pandas as pd
    m = mlflow.pyfunc.load_model("models:/dcg-grounder/1")   # or runs:/<run id>/grounder
    m.predict(pd.DataFrame({"utterance": ["go to the columbus capsule"], "world": ["paper_full"]}))
    #        kind                     symbols  confidence
    # 0    action  [action(navigate,columbus)]       0.99...

``world`` is a world's name in ``configs/worlds`` or a path to a world YAML file
(:func:`dcg.world.resolve_world`). The model's code is this checkout's packages
(``dcg``, ``features``, ``train``, ``pipeline``): the environment that loads it
needs them installed (``pip install -e .``), as :data:`pip_requirements` notes; the
git commit the model was trained at is in the run's tags and the model's metadata.

This module imports mlflow: import it only when a model is logged or loaded.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mlflow.pyfunc
import pandas as pd
from mlflow.pyfunc import PythonModel

#: the model's one artifact: the grounder's model directory (``Grounder.save``)
ARTIFACT = "model_dir"
#: the name the model is logged under in its run (``runs:/<run id>/grounder``)
MODEL_NAME = "grounder"
INPUT_COLUMNS = ("utterance", "world")
OUTPUT_COLUMNS = ("kind", "symbols", "confidence")


# PythonModel by its own name: mypy cannot resolve ``mlflow.pyfunc.PythonModel`` through mlflow's lazily
# loaded submodules.
class GrounderModel(PythonModel):
    """pyfunc wrapper of :class:`train.Grounder`: a DataFrame of utterances and worlds in,
    one row per utterance out (``kind``, the root ``symbols`` as canonical texts, ``confidence``)."""

    def load_context(self, context) -> None:
        from train import Grounder

        self._grounder = Grounder.load(context.artifacts[ARTIFACT])
        self._worlds: dict[str, Any] = {}

    def _world(self, ref: str):
        world = self._worlds.get(ref)
        if world is None:
            from dcg.world import resolve_world

            world = self._worlds[ref] = resolve_world(ref)
        return world

    def predict(self, context, model_input: pd.DataFrame, params: dict[str, Any] | None = None) -> pd.DataFrame:
        frame = model_input if isinstance(model_input, pd.DataFrame) else pd.DataFrame(model_input)
        missing = [c for c in INPUT_COLUMNS if c not in frame.columns]
        if missing:
            raise ValueError(f"the input needs the columns {list(INPUT_COLUMNS)}; missing: {missing}")
        rows = []
        for utterance, world in zip(frame["utterance"], frame["world"]):
            g = self._grounder.ground(str(utterance), self._world(str(world)))
            rows.append({"kind": g.kind.value, "symbols": [s.text for s in g.root],
                         "confidence": float(g.confidence)})
        return pd.DataFrame(rows, columns=list(OUTPUT_COLUMNS))


def signature():
    from mlflow.models import ModelSignature
    from mlflow.types.schema import Array, ColSpec, Schema

    return ModelSignature(
        inputs=Schema([ColSpec("string", "utterance"), ColSpec("string", "world")]),
        outputs=Schema([ColSpec("string", "kind"), ColSpec(Array("string"), "symbols"),
                        ColSpec("double", "confidence")]))


def pip_requirements() -> list[str]:
    """This checkout's runtime dependencies at their installed versions (the dcg packages
    themselves are not on PyPI: install the checkout where the model is loaded)."""
    from importlib import metadata

    out: list[str] = []
    try:
        requires = metadata.requires("astrobee-dcg") or []
    except metadata.PackageNotFoundError:
        requires = ["mlflow", "numpy", "scipy", "scikit-learn", "snowballstemmer", "pyyaml", "nltk"]
    for req in requires:
        if "extra ==" in req:
            continue
        name = req.split(";")[0].split("[")[0]
        for sep in ("<", ">", "=", "!", "~", " "):
            name = name.split(sep)[0]
        try:
            out.append(f"{name}=={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(name)
    if not any(r.startswith("pandas") for r in out):
        out.append(f"pandas=={pd.__version__}")
    return out


#: the example input logged with the model (the UI shows it; mlflow checks it against the model)
INPUT_EXAMPLE = {"utterance": ["go to the columbus capsule"], "world": ["paper_full"]}


def log_grounder(model_dir: str | Path, *, registered_model_name: str | None = None,
                 metadata: Mapping[str, Any] | None = None, input_example: bool = True):
    """Log ``model_dir`` as the active run's pyfunc model (and register it when a name is given);
    returns mlflow's ``ModelInfo`` (``model_uri``, ``registered_model_version``).

    The model is logged from code (:mod:`pipeline.harness.grounder_pyfunc`), not as a pickle.
    """
    import os

    from .progress import stage

    os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
    what = "logging the model to mlflow" + (f" and registering it as {registered_model_name}"
                                            if registered_model_name else "")
    with stage(what):    # copies the model directory and loads it back for the input example
        return mlflow.pyfunc.log_model(
            name=MODEL_NAME, python_model=str(Path(__file__).with_name("grounder_pyfunc.py")),
            artifacts={ARTIFACT: str(model_dir)}, signature=signature(),
            input_example=pd.DataFrame(INPUT_EXAMPLE) if input_example else None,
            pip_requirements=pip_requirements(), registered_model_name=registered_model_name,
            metadata=dict(metadata or {}))
