"""bench/models/wall_probe.py on a case small enough to check by hand.

One row of four cells, all in the forecast region (Level-1 unknown). Truth: a wall at column 0, free at 1-3.
Logits per cell (unknown, free, occupied): (0, 1, 0) everywhere but column 1, (0, 1, 5): the network puts
its wall one cell off.
- Bias 0: predicted wall at column 1 only. Occupied IoU 0 / 2 = 0; within one cell, the predicted wall has
  the true one as a neighbour and the true one the predicted, so hits = 1, union 1 + 1 - 1 = 1: IoU 1.
  Free: predicted 0, 2, 3 against true 1, 2, 3: 2 / 4 = 0.5.
- Bias 1.5: every cell's occupied logit (1.5 or 6.5) beats free (1): all four predicted occupied.
  Occupied IoU 1 / 4; within one cell, predicted hits 2 (columns 0 and 1 touch the true wall), true found 1,
  intersection min = 1, union 4 + 1 - 1 = 4: 0.25. Free IoU 0 / 3.
- Occupied probability: softmax(0, 1, 0)[2] = 1 / (2 + e) = 0.21194 on the wall; on the free cells
  (e^5 / (1 + e + e^5) + 2 x 0.21194) / 3 = (0.97555 + 0.42388) / 3 = 0.46648.
"""
import math
import os
import sys
import unittest

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench", "models"))

import wall_probe  # noqa: E402


class WallProbeTest(unittest.TestCase):
    def test_one_row_by_hand(self):
        logits = np.zeros((3, 1, 4), np.float32)
        logits[1] = 1.0
        logits[2, 0, 1] = 5.0
        truth = np.array([[1, 0, 0, 0]], np.int8)
        level1 = np.full((1, 4), -1, np.int8)
        probe = wall_probe.Probe(biases=(0.0, 1.5))
        probe.add(logits, truth, level1)
        iou = probe.inter / probe.union
        tol = probe.tol_inter / probe.tol_union
        self.assertEqual(iou[0, 2], 0.0)
        self.assertEqual(tol[0], 1.0)
        self.assertEqual(iou[0, 1], 0.5)
        self.assertEqual(iou[1, 2], 0.25)
        self.assertEqual(tol[1], 0.25)
        self.assertEqual(iou[1, 1], 0.0)
        self.assertAlmostEqual(probe.p_wall[0], 1 / (2 + math.e), places=5)
        e5 = math.exp(5.0)
        self.assertAlmostEqual(probe.p_free[0], (e5 / (1 + math.e + e5) + 2 / (2 + math.e)) / 3, places=5)

    def test_known_cells_are_left_out(self):
        logits = np.zeros((3, 1, 2), np.float32)
        logits[2] = 3.0                       # occupied everywhere
        truth = np.array([[1, 1]], np.int8)
        level1 = np.array([[1, -1]], np.int8)  # column 0 known in Level-1: not forecast region
        probe = wall_probe.Probe(biases=(0.0,))
        probe.add(logits, truth, level1)
        self.assertEqual((probe.inter[0, 2], probe.union[0, 2]), (1.0, 1.0))


if __name__ == "__main__":
    unittest.main()
