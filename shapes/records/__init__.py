"""Infrastructure every stage shares, kept apart from the shape domain: where things live
(:mod:`~shapes.records.paths`), result files written atomically with their provenance
(:mod:`~shapes.records.files`), and progress lines for long work (:mod:`~shapes.records.progress`).

``from shapes import records`` gives them all: ``records.write_json``, ``records.provenance``,
``records.REPO``, ``records.runs_root()``, ``records.Progress``, ``records.eta_seconds``.
"""
from .files import *  # noqa: F401,F403  (the writers, hashes and provenance)
from .files import _atomic, _plain, _versions  # noqa: F401  (used by callers and tests)
from .paths import REPO, RESULTS, RUN_LOCK, STUDIES, collected_copy, in_use, portable, portable_path, runs_root, samples_root, table_logs, table_runs  # noqa: F401
from .progress import Progress, eta_seconds  # noqa: F401

__all__ = ["REPO", "RESULTS", "RUN_LOCK", "STUDIES", "in_use", "collected_copy", "runs_root", "table_runs", "table_logs", "samples_root", "portable", "portable_path", "Progress", "eta_seconds",
           "write_bytes", "write_text", "write_json", "write_csv", "write_figure", "sha256", "sha256_text",
           "git_commit", "code_files", "provenance", "MANIFEST", "MixedOutputs", "OutputFolderError",
           "check_out_folder", "swapped_folder", "replace_folder", "check_same_run", "report_failures", "umask"]
