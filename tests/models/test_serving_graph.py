"""The serving graph (networks.ServingForecaster) computes what the reference graph computes.

Expected values, derived:
- film_channels_last is x * (1 + gamma) + beta per (sample, channel), the broadcast FiLM applies; in
  float64 both are exact to rounding, so they agree to 1e-12 for every shape, including the widened view
  (16 channels, even width: 4 pixels side by side) and the shapes it cannot widen (odd width: k = 1).
- ServingForecaster in float32 equals ExportedForecaster (the reference the golden outputs come from) to
  float rounding: the padded one-hot built from the int8 grid padded with -1 is the same tensor for cells in
  {-1, 0, 1}, and the unknown-filled border of the probabilities is the same values.
- In bfloat16 (8 bits of mantissa) the classes agree on at least 99% of the cells of a trained-like
  random model and the heatmap within 0.05.
- The same three hold for compact-skip (its full-resolution branch given non-zero weights), whose graph adds
  the branch on the padded input inside each network.
"""
import os
import sys
import unittest

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "models"))

from pace_models import encoding, networks  # noqa: E402


class FilmChannelsLastTest(unittest.TestCase):
    def test_matches_broadcast_film_on_every_shape(self):
        torch.manual_seed(0)
        for b, c, h, w in [(1, 16, 8, 8), (2, 16, 6, 128), (3, 32, 4, 6), (2, 128, 2, 2), (2, 16, 5, 7),
                           (1, 3, 4, 9)]:
            x = torch.randn(b, c, h, w, dtype=torch.float64).contiguous(memory_format=torch.channels_last)
            gamma = torch.randn(b, c, dtype=torch.float64)
            beta = torch.randn(b, c, dtype=torch.float64)
            want = x * (1.0 + gamma[:, :, None, None]) + beta[:, :, None, None]
            got = networks.film_channels_last(x, gamma, beta)
            self.assertEqual(got.shape, want.shape)
            self.assertLess(float((got - want).abs().max()), 1e-12, (b, c, h, w))


class ServingForecasterTest(unittest.TestCase):
    CONFIG = "compact"

    def setUp(self):
        torch.manual_seed(5)
        self.model = networks.Forecaster(networks.CONFIGS[self.CONFIG]).eval()
        for m in self.model.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.1, 0.1)
                m.running_var.uniform_(0.5, 1.5)
            if isinstance(m, networks.FiLM):  # non-identity FiLM, as after training
                torch.nn.init.normal_(m.proj.weight, std=0.05)
        rng = np.random.default_rng(2)
        self.level1 = torch.from_numpy(rng.integers(-1, 2, size=(2, 240, 240)).astype(np.int8))
        self.level1[0, :50] = -1  # a block of unknown, like a real Level-1
        self.enc = torch.from_numpy(encoding.encode_batch(np.array([[[3, 2, 1], [0, 0, 0], [0, 0, 0]],
                                                                    [[2, 4, 3], [1, 6, 2], [0, 0, 0]]])))
        with torch.no_grad():
            self.want = networks.ExportedForecaster(self.model)(self.level1, self.enc)

    def test_float32_equals_the_reference(self):
        with torch.no_grad():
            got = networks.ServingForecaster(self.model, torch.float32).eval()(self.level1, self.enc)
        self.assertTrue(torch.equal(got[0], self.want[0]))
        self.assertLess(float((got[1] - self.want[1]).abs().max()), 1e-5)
        self.assertLess(float((got[2] - self.want[2]).abs().max()), 1e-5)

    def test_bfloat16_stays_close_to_the_reference(self):
        with torch.no_grad():
            got = networks.ServingForecaster(self.model, torch.bfloat16).eval()(self.level1, self.enc)
        self.assertEqual(got[1].dtype, torch.float32)
        self.assertEqual(got[2].dtype, torch.float32)
        self.assertGreaterEqual(float((got[0] == self.want[0]).float().mean()), 0.99)
        self.assertLess(float((got[2] - self.want[2]).abs().max()), 0.05)

    def test_reference_model_is_left_unchanged(self):
        networks.ServingForecaster(self.model, torch.bfloat16)
        self.assertTrue(all(p.dtype == torch.float32 for p in self.model.parameters()))
        self.assertFalse(any(m.serving for m in self.model.modules() if isinstance(m, networks.FiLM)))


class ServingForecasterSkipTest(ServingForecasterTest):
    CONFIG = "compact-skip"


if __name__ == "__main__":
    unittest.main()
