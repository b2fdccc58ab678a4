"""LightningDataModules.

`RadharDataModule`: the RadHAR training root (split into train / validation BY FILE, stratified by
activity, so neighbouring windows never straddle the split) and a separate test root, evaluated once.
The two roots are separate settings; the test root is never looked for under the training root.
Augmentation (``augment``, :class:`radteach.data.radhar.Augment`) applies to the training windows only;
validation and test windows are always the regular, unchanged ones.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import lightning as L
from torch.utils.data import DataLoader

from radteach.errors import ConfigError


class RadharDataModule(L.LightningDataModule):
    """train_root / test_root: ``<root>/<activity>/*.txt`` folders; input: ``points`` or ``voxels``;
    window / stride: frames per window and between windows (the authors' 60 / 10); max_points: points
    kept per frame; val_fraction: share of training FILES held out; limit_files: keep only this many
    files per activity and root (smoke runs); cache_dir: parsed-file cache; augment: training-only
    augmentation, a mapping of :class:`radteach.data.radhar.Augment`'s fields (``time_shift``,
    ``rotate_deg``, ``scale``, ``jitter_m``, ``point_drop``; None or all 0: off)."""

    num_features = 5

    def __init__(
        self,
        train_root: str | None,
        test_root: str | None = None,
        input: str = "points",
        window: int = 60,
        stride: int = 10,
        max_points: int = 64,
        val_fraction: float = 0.2,
        batch_size: int = 64,
        num_workers: int = 0,
        seed: int = 0,
        limit_files: int | None = None,
        cache_dir: str | None = None,
        augment: Mapping[str, Any] | None = None,
    ):
        super().__init__()
        if not train_root:
            raise ConfigError("data.train_root is missing, expected the RadHAR training folder (<root>/<activity>/)")
        if test_root and Path(test_root).resolve().is_relative_to(Path(train_root).resolve()):
            raise ConfigError(f"data.test_root {test_root} lies inside data.train_root {train_root}, expected "
                              "two separate folders")
        if input not in ("points", "voxels"):
            raise ConfigError(f"data.input is '{input}', expected points or voxels")
        self.train_root, self.test_root = train_root, test_root
        self.input, self.window, self.stride, self.max_points = input, window, stride, max_points
        self.val_fraction, self.batch_size, self.num_workers, self.seed = val_fraction, batch_size, num_workers, seed
        self.limit_files, self.cache_dir = limit_files, cache_dir
        from radteach.data.radhar import Augment

        self.augment = Augment.from_config(augment)  # checked here, before any file is read
        self.train_recordings = self.val_recordings = self.test_recordings = None

    @property
    def class_names(self) -> list[str]:
        from radteach.io.radhar import ACTIVITIES

        return list(ACTIVITIES)

    @property
    def num_classes(self) -> int:
        return len(self.class_names)

    def _load(self, root: str) -> list:
        from radteach.io.radhar import load_root

        recordings = load_root(root, cache_dir=self.cache_dir)
        if self.limit_files:
            kept, per_class = [], {}
            for r in recordings:
                per_class[r.activity] = per_class.get(r.activity, 0) + 1
                if per_class[r.activity] <= self.limit_files:
                    kept.append(r)
            recordings = kept
        return recordings

    def _dataset(self, recordings: list, train: bool = False):
        from radteach.data.radhar import RadharWindows

        return RadharWindows(recordings, mode=self.input, length=self.window, stride=self.stride,
                             max_points=self.max_points, augment=self.augment if train else None)

    def setup(self, stage: str | None = None) -> None:
        from radteach.data.radhar import split_by_file

        if stage in (None, "fit", "validate") and self.train_recordings is None:
            recordings = self._load(self.train_root)
            train_idx, val_idx = split_by_file(recordings, val_fraction=self.val_fraction, seed=self.seed)
            self.train_recordings = [recordings[i] for i in train_idx]
            self.val_recordings = [recordings[i] for i in val_idx]
        if stage in (None, "test") and self.test_recordings is None:
            if not self.test_root:
                raise ConfigError("data.test_root is missing, expected the RadHAR test folder")
            self.test_recordings = self._load(self.test_root)

    def _loader(self, recordings: list, train: bool) -> DataLoader:
        """Training: shuffled and augmented; validation and test: in order, never augmented."""
        from radteach.data.radhar import collate_windows

        return DataLoader(self._dataset(recordings, train=train), batch_size=self.batch_size, shuffle=train,
                          num_workers=self.num_workers, collate_fn=collate_windows,
                          persistent_workers=self.num_workers > 0)

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_recordings, train=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.val_recordings, train=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.test_recordings, train=False)


