"""bench/nav/trace_summary.py on a trace small enough to count by hand.

Case a, top speed 3, five periods with v = 3.0, 2.995, 2.6, 1.0, -1.0: at top 2 (3.0 and 2.995 >= 2.99),
within 0.5 below 1 (2.6), backing 1 (-1.0 < -0.5), backwards 1.0 m/s * 0.1 s = 0.1 m.
Case b, top speed 2, two periods, v = -0.4 and 2.0: at top 1, backing 0 (-0.4 is slower than 0.5 m/s),
backwards 0.04 m.
"""
import os
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench", "nav"))

import trace_summary  # noqa: E402


class TraceSummaryTest(unittest.TestCase):
    def test_by_hand(self):
        rows = [{"case": "a", "speed": "3.000000", "v": v} for v in ("3.0", "2.995", "2.6", "1.0", "-1.0")]
        rows += [{"case": "b", "speed": "2.000000", "v": v} for v in ("-0.4", "2.0")]
        table = trace_summary.summarise(rows)
        n, top, near, back, metres = table[("a", 3.0)]
        self.assertEqual(n, 5)
        self.assertAlmostEqual(top, 2 / 5)
        self.assertAlmostEqual(near, 1 / 5)
        self.assertAlmostEqual(back, 1 / 5)
        self.assertAlmostEqual(metres, 0.1)
        n, top, near, back, metres = table[("b", 2.0)]
        self.assertEqual((n, top, near, back), (2, 0.5, 0.0, 0.0))
        self.assertAlmostEqual(metres, 0.04)


if __name__ == "__main__":
    unittest.main()
