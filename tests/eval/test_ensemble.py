"""Student + baseline averaging: the weight comes from validation windows, the figures from test windows."""

import numpy as np
import pytest
import torch

from radteach.errors import DataFormatError
from radteach.eval.ensemble import MeanOfClassifiers, choose_weight, ensemble_metrics, file_accuracy

# Three windows of classes 0, 1, 2. The student is sure and wrong on the last; the baseline is unsure
# and wrong on the first: only a mix is right on all three.
STUDENT = np.array([[0.9, 0.05, 0.05], [0.1, 0.8, 0.1], [0.0, 0.9, 0.1]])
BASELINE = np.array([[0.3, 0.4, 0.3], [0.2, 0.6, 0.2], [0.1, 0.1, 0.8]])
LABELS = np.array([0, 1, 2])


def test_the_mix_beats_both_and_ties_go_to_the_plain_average():
    assert np.mean(STUDENT.argmax(1) == LABELS) == np.mean(BASELINE.argmax(1) == LABELS) == pytest.approx(2 / 3)
    w, acc = choose_weight(STUDENT, BASELINE, LABELS)
    # by hand: window 0 needs 0.3 + 0.6 w > 0.4 − 0.35 w (w > 0.105), window 2 needs 0.8 − 0.7 w > 0.1 + 0.8 w
    # (w < 0.467): 0.2, 0.3, 0.4 all score 1.0; 0.4 is nearest the plain average
    assert acc == 1.0 and w == 0.4


def test_test_windows_use_the_validation_weight_and_files_vote():
    metrics = ensemble_metrics((STUDENT, STUDENT), (BASELINE, BASELINE), LABELS, LABELS, ["a", "a", "b"])
    assert metrics == {"ensemble/weight": 0.4, "ensemble/val_acc": 1.0, "ensemble/test_acc": 1.0,
                       "ensemble/test_file_acc": 1.0}  # fmt: skip
    assert file_accuracy(np.array([0, 1, 1, 2]), np.array([0, 0, 0, 2]), ["a", "a", "a", "b"]) == 0.5


def test_windows_that_do_not_line_up_are_refused():
    with pytest.raises(DataFormatError, match="baseline has 2 / 3"):
        ensemble_metrics((STUDENT, STUDENT), (BASELINE[:2], BASELINE), LABELS, LABELS, ["a"] * 3)


def test_a_weight_chosen_before_is_applied_without_validation_windows():
    # w = 0.8 is right on windows 0 and 1 only: window 0 needs w > 0.105, window 2 needs w < 0.467
    metrics = ensemble_metrics((None, STUDENT), (None, BASELINE), None, LABELS, ["a", "b", "c"], weight=0.8)
    assert metrics == {"ensemble/weight": 0.8, "ensemble/test_acc": pytest.approx(2 / 3),
                       "ensemble/test_file_acc": pytest.approx(2 / 3)}  # fmt: skip


def test_the_mean_of_classifiers_averages_their_probabilities():
    class Fixed(torch.nn.Module):
        def __init__(self, logits):
            super().__init__()
            self.logits = torch.tensor(logits)

        def forward(self, batch):
            return self.logits.expand(len(batch["x"]), -1)

    a, b = [2.0, 0.0, -1.0], [0.0, 3.0, 0.0]
    out = MeanOfClassifiers([Fixed(a), Fixed(b)])({"x": torch.zeros(4)})
    expected = (np.exp(a) / np.exp(a).sum() + np.exp(b) / np.exp(b).sum()) / 2
    np.testing.assert_allclose(out.softmax(-1).numpy(), np.tile(expected, (4, 1)), rtol=1e-6)
