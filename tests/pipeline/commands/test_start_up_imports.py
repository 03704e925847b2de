"""`dcg ground` starts at once: it imports neither scipy, nltk, mlflow nor torch (#20)."""

from __future__ import annotations

import subprocess
import sys

from pipeline.harness import tracking

ROOT = tracking.repo_root()


def test_grounding_from_text_imports_no_scipy_nltk_mlflow_or_torch(tmp_path):
    model = tmp_path / "m"
    train = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "train", "--set", "corpus.tags=[paper]",
         "--set", "corpus.path=data/corpus/train.jsonl", "--set", f"output_dir={model}", "--no-mlflow", "--quiet"],
        cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert train.returncode == 0, train.stderr[-2000:]
    code = f"""
import sys
from pipeline.cli import main
assert main(["ground", "--model", "{model}", "--world", "paper_full", "go to the columbus capsule"]) == 0
heavy = [m for m in ("scipy", "scipy.sparse", "nltk", "mlflow", "torch", "sklearn") if m in sys.modules]
assert not heavy, f"grounding imported {{heavy}}"
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "action(navigate,columbus)" in done.stdout
