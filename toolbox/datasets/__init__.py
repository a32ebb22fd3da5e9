"""Robots and benchmark problems fetched once into a user cache, and a reader for MoveIt problems.

``python -m toolbox.datasets fetch motionbenchmaker`` downloads the pinned archive, verifies its
sha256 and unpacks what is needed; :func:`dataset_path` finds it afterwards (nothing downloads
at run time). :func:`read_problem` and :func:`read_family` read MotionBenchMaker / MoveIt
planning scenes and motion-plan requests into plain data (no Drake).
"""

from toolbox.datasets.cache import DatasetError, DatasetNotFound, cache_root, dataset_path
from toolbox.datasets.catalog import DATASETS, Dataset
from toolbox.datasets.moveit import (MoveItProblem, Obstacle, ProblemError, ProblemFiles, family_files,
                                     read_family, read_problem)

__all__ = ["DATASETS", "Dataset", "DatasetError", "DatasetNotFound", "MoveItProblem", "Obstacle",
           "ProblemError", "ProblemFiles", "cache_root", "dataset_path", "family_files", "read_family", "read_problem"]
