"""armrecruit.io: read and write trajectory files (OpenSim Storage ``.mot``/``.sto``, CSV).

Only this package reads or writes trajectory files. Importing it does no work.
"""

from __future__ import annotations

from armrecruit.io.csv import CsvTable as CsvTable
from armrecruit.io.csv import read_csv as read_csv
from armrecruit.io.storage import StorageTable as StorageTable
from armrecruit.io.storage import read_storage as read_storage
from armrecruit.io.storage import write_storage as write_storage
from armrecruit.io.trajectory import Trajectory as Trajectory
from armrecruit.io.trajectory import TrajectoryInfo as TrajectoryInfo
from armrecruit.io.trajectory import describe_trajectory as describe_trajectory
from armrecruit.io.trajectory import read_trajectory as read_trajectory

__all__ = [
    "CsvTable",
    "StorageTable",
    "Trajectory",
    "TrajectoryInfo",
    "describe_trajectory",
    "read_csv",
    "read_storage",
    "read_trajectory",
    "write_storage",
]
