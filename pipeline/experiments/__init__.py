"""Experiments: sweeps of training configs, run in parallel, tracked in mlflow, reported.

* :mod:`.spec`: sweep files (:class:`SweepSpec`), their variants and trials;
* :mod:`.results`: the trial-function interface, :class:`TrialResult`, ``trials.jsonl``;
* :mod:`.backends`: serial, local processes, Ray;
* :mod:`.runner`: :func:`run_sweep` (mlflow parent/child runs, resume, progress);
* :mod:`.report`: comparison tables and plots; :mod:`.stats`: t-intervals;
* :mod:`.dcg_trial`: the trial function that trains and scores the DCG grounder
  (K-fold cross-validation or a held-out split).
"""

from .backends import LocalBackend, RayBackend, SerialBackend, make_backend
from .results import TrialFunction, TrialOutput, TrialResult, TrialStore, execute_trial
from .runner import SweepOutcome, run_sweep
from .spec import Evaluation, SweepSpec, Trial, Variant, load_sweep, trial_id

__all__ = [
    "Evaluation", "LocalBackend", "RayBackend", "SerialBackend", "SweepOutcome", "SweepSpec",
    "Trial", "TrialFunction", "TrialOutput", "TrialResult", "TrialStore", "Variant",
    "execute_trial", "load_sweep", "make_backend", "run_sweep", "trial_id",
]
