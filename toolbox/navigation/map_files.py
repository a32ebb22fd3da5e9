"""Terrain maps from files: an overhead image with a class map and its legend, or with a
cost image; every problem a :class:`MapFileError` whose message starts with the file's path.
The procedural maps are in :mod:`toolbox.navigation.terrain`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only
    from toolbox.navigation.config import ClassMapFiles, CostMapFiles, TerrainClass


class MapFileError(ValueError):
    """A map file that cannot be used; the message starts with the file's path."""


@dataclass(frozen=True)
class TerrainMap:
    overhead_rgb: np.ndarray
    """(H, W, 3) uint8 overhead colour image, one pixel per cell."""
    cost_per_m: np.ndarray
    """(H, W) float64 mobility cost per metre; ``inf`` where lethal."""
    class_map: np.ndarray | None
    """(H, W) int16 index into ``class_names`` (None for maps given as a cost image)."""
    class_names: tuple[str, ...]
    cell_size_m: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.cost_per_m.shape  # type: ignore[return-value]

    @property
    def lethal(self) -> np.ndarray:
        return ~np.isfinite(self.cost_per_m)

    @property
    def max_finite_cost_per_m(self) -> float:
        finite = self.cost_per_m[np.isfinite(self.cost_per_m)]
        return float(finite.max()) if finite.size else 1.0

    def cell_of(self, xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) integer cells of world points (..., 2); may fall outside the map."""
        xy = np.asarray(xy_m, dtype=float)
        return (np.floor(xy[..., 1] / self.cell_size_m).astype(np.intp),
                np.floor(xy[..., 0] / self.cell_size_m).astype(np.intp))

    def centre_of(self, row: np.ndarray | int, col: np.ndarray | int) -> np.ndarray:
        """World (x, y) of cell centres."""
        return np.stack([(np.asarray(col) + 0.5) * self.cell_size_m,
                         (np.asarray(row) + 0.5) * self.cell_size_m], axis=-1)


def cost_from_classes(class_map: np.ndarray, classes: Sequence[TerrainClass]) -> np.ndarray:
    table = np.asarray([np.inf if c.lethal else c.cost_per_m for c in classes], dtype=np.float64)
    return table[class_map]


def read_png(path: str, mode: str) -> np.ndarray:
    """Read an image file as a numpy array in PIL ``mode`` ("RGB" or "L")."""
    from PIL import Image, UnidentifiedImageError

    from toolbox.safe_files import (
        MAX_REFERENCED_FILE_BYTES,
        FileProblem,
        check_regular_file,
    )

    try:
        check_regular_file(path, MAX_REFERENCED_FILE_BYTES, "map file")  # no FIFO, no device
        with Image.open(Path(path)) as image:
            return np.asarray(image.convert(mode))
    except FileProblem as error:
        raise MapFileError(f"{path}: map file not found" if error.missing else str(error)) from None
    except FileNotFoundError as error:
        raise MapFileError(f"{path}: map file not found") from error
    except (UnidentifiedImageError, OSError, ValueError) as error:
        raise MapFileError(f"{path}: cannot read the map image ({error})") from error


def _check_same_size(overhead: np.ndarray, other: np.ndarray, overhead_path: str,
                     other_path: str) -> None:
    if overhead.shape[:2] != other.shape[:2]:
        raise MapFileError(
            f"{other_path}: size {other.shape[1]}x{other.shape[0]} does not match the overhead "
            f"image {overhead_path} ({overhead.shape[1]}x{overhead.shape[0]})"
        )
    if min(overhead.shape[:2]) < 8:
        raise MapFileError(f"{overhead_path}: map of {overhead.shape[1]}x{overhead.shape[0]} "
                           "pixels is too small (at least 8x8)")


def load_class_map_files(config: ClassMapFiles, classes: Sequence[TerrainClass]) -> TerrainMap:
    overhead = read_png(config.overhead_png, "RGB")
    coded = read_png(config.class_map_png, "RGB")
    _check_same_size(overhead, coded, config.overhead_png, config.class_map_png)
    names = tuple(c.name for c in classes)
    key = (coded[..., 0].astype(np.int64) << 16) | (coded[..., 1].astype(np.int64) << 8) | coded[..., 2]
    class_map = np.full(key.shape, -1, dtype=np.int16)
    for entry in config.legend:
        r, g, b = entry.colour_rgb
        class_map[key == ((r << 16) | (g << 8) | b)] = names.index(entry.terrain)
    unknown = class_map < 0
    if unknown.any():
        row, col = np.argwhere(unknown)[0]
        colour = tuple(int(v) for v in coded[row, col])
        raise MapFileError(
            f"{config.class_map_png}: {int(unknown.sum())} pixels have colours missing from the "
            f"legend, first {colour} at column {col}, row {row}; legend colours: "
            f"{[tuple(e.colour_rgb) for e in config.legend]}"
        )
    cost = cost_from_classes(class_map, classes)
    if np.isinf(cost).all():
        raise MapFileError(f"{config.class_map_png}: every cell is lethal")
    return TerrainMap(overhead_rgb=overhead, cost_per_m=cost, class_map=class_map,
                      class_names=names, cell_size_m=config.cell_size_m)


def load_cost_map_files(config: CostMapFiles) -> TerrainMap:
    overhead = read_png(config.overhead_png, "RGB")
    grey = read_png(config.cost_map_png, "L").astype(np.float64)
    _check_same_size(overhead, grey, config.overhead_png, config.cost_map_png)
    cost = config.cost_per_m_at_0 + grey / 255.0 * (config.cost_per_m_at_255 - config.cost_per_m_at_0)
    cost[grey >= config.lethal_at_or_above] = np.inf
    if np.isinf(cost).all():
        raise MapFileError(f"{config.cost_map_png}: every cell is lethal "
                           f"(all values >= lethal_at_or_above={config.lethal_at_or_above})")
    return TerrainMap(overhead_rgb=overhead, cost_per_m=cost, class_map=None, class_names=(),
                      cell_size_m=config.cell_size_m)


