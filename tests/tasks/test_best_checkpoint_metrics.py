"""The tested checkpoint is reported under the monitored metric's name, with its epoch."""

import lightning as L
import torch
from torch.utils.data import DataLoader, TensorDataset

from radteach.tasks.train import best_checkpoint_metrics


class PeaksAtEpochOne(L.LightningModule):
    """Logs a validation score of -(epoch - 1)^2: best (0.0) at epoch 1 of 0..3."""

    def __init__(self) -> None:
        super().__init__()
        self.weight = torch.nn.Parameter(torch.zeros(1))

    def training_step(self, batch, batch_idx):
        return (self.weight - batch[0]).pow(2).mean()

    def validation_step(self, batch, batch_idx):
        self.log("val/score", -float((self.current_epoch - 1) ** 2))

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.1)


def test_best_checkpoint_is_named_after_the_monitor_and_gives_its_epoch(tmp_path):
    loader = DataLoader(TensorDataset(torch.ones(4, 1)), batch_size=2)
    checkpoint = L.pytorch.callbacks.ModelCheckpoint(dirpath=tmp_path, monitor="val/score", mode="max", filename="best")
    trainer = L.Trainer(max_epochs=4, callbacks=[checkpoint], logger=False, enable_progress_bar=False,
                        enable_model_summary=False, default_root_dir=tmp_path)
    trainer.fit(PeaksAtEpochOne(), loader, loader)
    assert best_checkpoint_metrics(checkpoint) == {"val/best_score": 0.0, "val/best_epoch": 1.0}


def test_no_checkpoint_callback_reports_nothing():
    assert best_checkpoint_metrics(None) == {}
