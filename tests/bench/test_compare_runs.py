"""bench/nav/compare_runs.py's McNemar p, by hand.

Exact two-sided McNemar on b and c discordant pairs: 2 * sum_{k <= min(b, c)} C(b + c, k) / 2^(b + c).
- 2 / 12: n 14, C(14, 0..2) = 1 + 14 + 91 = 106, p = 212 / 16384 = 0.012939...
- 7 / 10: n 17, C(17, 0..7) = 1 + 17 + 136 + 680 + 2380 + 6188 + 12376 + 19448 = 41226,
  p = 82452 / 131072 = 0.62906...
- 8 / 8: the sum passes half the mass, so p is capped at 1; 0 / 0 (no discordant pair) is 1.
driven_ratio: pairs (10, 11) and (20, 22) give 33 / 30 - 1 = +10.0%; a pair without driven_m is left out,
and none left gives "-".
"""
import os
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench", "nav"))

import compare_runs  # noqa: E402


class McNemarTest(unittest.TestCase):
    def test_by_hand(self):
        self.assertAlmostEqual(compare_runs.mcnemar_exact_p(2, 12), 212 / 16384, places=12)
        self.assertAlmostEqual(compare_runs.mcnemar_exact_p(12, 2), 212 / 16384, places=12)
        self.assertAlmostEqual(compare_runs.mcnemar_exact_p(7, 10), 82452 / 131072, places=12)
        self.assertEqual(compare_runs.mcnemar_exact_p(8, 8), 1.0)
        self.assertEqual(compare_runs.mcnemar_exact_p(0, 0), 1.0)


class DrivenRatioTest(unittest.TestCase):
    def test_by_hand(self):
        before = [{"driven_m": "10"}, {"driven_m": "20"}, {"driven_m": ""}]
        after = [{"driven_m": "11"}, {"driven_m": "22"}, {"driven_m": "5"}]
        self.assertEqual(compare_runs.driven_ratio(before, after), "+10.0%")
        self.assertEqual(compare_runs.driven_ratio([{}], [{"driven_m": "3"}]), "-")


if __name__ == "__main__":
    unittest.main()
